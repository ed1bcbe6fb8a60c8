//! Crash-safe, resumable campaign directories (`montecarlo --resume`): a campaign killed with
//! SIGKILL or interrupted with SIGINT part-way and resumed has the same runs file, byte for byte,
//! and the same summary (but for the wall time) as an uninterrupted one; a resume that does not
//! match the manifest is exit 2 naming what differs; SIGTERM stops a campaign within a second.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs of the interrupted campaigns, their block size (a checkpoint every BLOCK runs) and the
/// checkpoint after which they are stopped. A scenario is about blocks and crash points, not run
/// counts: the stop lands part-way through one of the 60 blocks, at least KILL_AT runs in, while
/// RUNS - KILL_AT runs (a few hundred milliseconds of a debug build) are still to fly, far longer
/// than the 5 ms between two looks at the checkpoint.
const RUNS: u64 = 300;
const BLOCK: &str = "5";
const KILL_AT: u64 = 50;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_montecarlo"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("montecarlo-resume-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

fn campaign_args(out: &Path, format: &str, runs: u64) -> Vec<String> {
    let runs = runs.to_string();
    [
        "--runs",
        &runs,
        "--seed",
        "5",
        "--threads",
        "2",
        "--quiet",
        "--block-runs",
        BLOCK,
        "--format",
        format,
        "--out",
    ]
    .iter()
    .map(ToString::to_string)
    .chain([out.to_str().unwrap().to_string()])
    .collect()
}

fn run(args: &[String]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn next_run(dir: &Path) -> u64 {
    std::fs::read_to_string(dir.join("checkpoint.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["next_run"].as_u64())
        .unwrap_or(0)
}

/// Starts the campaign and waits until at least `at` runs are checkpointed.
fn start_and_wait(args: &[String], dir: &Path, at: u64) -> Child {
    let mut child = bin().args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let deadline = Instant::now() + Duration::from_secs(600);
    while next_run(dir) < at {
        assert!(child.try_wait().unwrap().is_none(), "the campaign ended before {at} runs were checkpointed");
        assert!(Instant::now() < deadline, "no checkpoint of {at} runs");
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_time_s");
    o.remove("runs_per_s");
    // The checksum covers the wall time.
    o.remove("crc32c");
    v
}

/// The runs file's bytes: runs.csv, or every part of runs.parquet in order.
fn runs_bytes(dir: &Path, format: &str) -> Vec<(String, Vec<u8>)> {
    if format == "csv" {
        return vec![("runs.csv".into(), std::fs::read(dir.join("runs.csv")).unwrap())];
    }
    let mut parts: Vec<_> =
        std::fs::read_dir(dir.join("runs.parquet")).unwrap().map(|e| e.unwrap().path()).collect();
    parts.sort();
    parts
        .into_iter()
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(p).unwrap()))
        .collect()
}

fn reference(format: &str, tag: &str) -> (PathBuf, serde_json::Value) {
    let d = tmp(&format!("whole-{format}-{tag}"));
    let out = run(&campaign_args(&d, format, RUNS));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = summary_without_timing(&d);
    assert_eq!((s["complete"].as_bool(), s["format"].as_str()), (Some(true), Some(format)));
    (d, s)
}

fn resume_and_compare(d: &Path, whole: &Path, whole_summary: &serde_json::Value, format: &str) {
    let mut args = campaign_args(d, format, RUNS);
    args.push("--resume".into());
    // A resumed campaign keeps the manifest's blocks, whatever --block-runs says.
    let i = args.iter().position(|a| a == "--block-runs").unwrap();
    args[i + 1] = "7".into();
    let out = bin().args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(runs_bytes(d, format) == runs_bytes(whole, format), "{format}: the resumed runs file differs");
    assert_eq!(&summary_without_timing(d), whole_summary);
    std::fs::remove_dir_all(d).ok();
}

fn sigkill_then_resume(format: &str) {
    let (whole, whole_summary) = reference(format, "kill");
    let d = tmp(&format!("killed-{format}"));
    let mut child = start_and_wait(&campaign_args(&d, format, RUNS), &d, KILL_AT);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let done = next_run(&d);
    assert!((KILL_AT..RUNS).contains(&done), "killed after {done} runs");
    resume_and_compare(&d, &whole, &whole_summary, format);
    std::fs::remove_dir_all(&whole).ok();
}

fn sigint_then_resume(format: &str) {
    let (whole, whole_summary) = reference(format, "int");
    let d = tmp(&format!("interrupted-{format}"));
    let child = start_and_wait(&campaign_args(&d, format, RUNS), &d, KILL_AT);
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted") && stderr.contains("--resume"), "{stderr}");
    let partial = summary_without_timing(&d);
    let done = next_run(&d);
    assert!((KILL_AT..RUNS).contains(&done), "interrupted after {done} runs");
    assert_eq!(partial["complete"], false);
    assert_eq!(partial["runs"].as_u64(), Some(done), "the partial summary counts the written runs");
    resume_and_compare(&d, &whole, &whole_summary, format);
    std::fs::remove_dir_all(&whole).ok();
}

#[test]
fn a_campaign_killed_part_way_and_resumed_equals_an_uninterrupted_one() {
    sigkill_then_resume("csv");
}

#[test]
fn a_campaign_interrupted_by_sigint_exits_130_and_resumes_to_the_same_files() {
    sigint_then_resume("csv");
}

/// A site campaign at dispersion scale 3 (its runs the hardest to end: long coasts, raises and
/// sites given up) stops within a second of SIGTERM, exit 130, with its finished runs
/// committed.
#[test]
fn sigterm_ends_a_site_campaign_at_dispersion_scale_3_within_a_second() {
    let d = tmp("sigterm-site");
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/pinpoint.toml");
    let mut args = campaign_args(&d, "csv", 2000);
    args.extend(["--dispersion-scale", "3", "--config", config.to_str().unwrap()].map(String::from));
    let child = start_and_wait(&args, &d, 10);
    let sent = Instant::now();
    let kill = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let took = sent.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(took < Duration::from_secs(1), "SIGTERM took {took:?} to end the campaign");
    let done = next_run(&d);
    assert!((10..2000).contains(&done), "stopped after {done} runs");
    std::fs::remove_dir_all(&d).ok();
}

#[cfg(feature = "parquet")]
#[test]
fn parquet_campaigns_resume_to_the_same_files() {
    sigkill_then_resume("parquet");
    sigint_then_resume("parquet");
}

/// What a build without the `parquet` feature answers to `--format parquet`
/// ([`DirError::FormatUnavailable`], a usage error of the binary: exit 2): how to build it.
#[test]
fn the_message_without_parquet_says_how_to_build_it() {
    let e = lander_sim::campaign_dir::DirError::FormatUnavailable.to_string();
    assert!(e.contains("--format parquet") && e.contains("--features parquet"), "{e}");
}

#[cfg(not(feature = "parquet"))]
#[test]
fn parquet_without_the_feature_is_exit_2_saying_how_to_build_it() {
    let d = tmp("no-parquet");
    let out = run(&campaign_args(&d, "parquet", 2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--features parquet"), "{stderr}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_resume_that_does_not_match_the_manifest_is_exit_2_naming_what_differs() {
    let d = tmp("mismatch");
    let out = run(&campaign_args(&d, "csv", 3));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let cfg = d.join("thrust.toml");
    std::fs::write(&cfg, "[vehicle]\nthrust = 4000.0\n").unwrap();
    let cases: [(&[&str], &[&str]); 5] = [
        (&["--seed", "6"], &["seed: 5 in the directory, 6 asked"]),
        (&["--runs", "4"], &["runs: 3 in the directory, 4 asked"]),
        (&["--dispersion-scale", "0.5"], &["dispersion_scale: 1.0 in the directory, 0.5 asked"]),
        (&["--config", cfg.to_str().unwrap()], &["config.vehicle.thrust", "4000.0 asked"]),
        (&["--format", "parquet"], &["format: csv in the directory, parquet asked"]),
    ];
    for (change, expect) in cases {
        // The changed flag replaces the campaign's own.
        let base = campaign_args(&d, "csv", 3);
        let mut args: Vec<String> = Vec::new();
        let mut i = 0;
        while i < base.len() {
            if base[i] == change[0] {
                i += 2;
                continue;
            }
            args.push(base[i].clone());
            i += 1;
        }
        args.push("--resume".into());
        args.extend(change.iter().map(ToString::to_string));
        let out = run(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{change:?}: {stderr}");
        for e in expect {
            assert!(stderr.contains(e), "{change:?}: {stderr}");
        }
    }
    let empty = tmp("nothing");
    let mut args = campaign_args(&empty, "csv", 3);
    args.push("--resume".into());
    let out = run(&args);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no manifest.json"));
    // Resuming a finished campaign changes nothing.
    let before = std::fs::read(d.join("runs.csv")).unwrap();
    let mut args = campaign_args(&d, "csv", 3);
    args.push("--resume".into());
    assert!(run(&args).status.success());
    assert_eq!(std::fs::read(d.join("runs.csv")).unwrap(), before);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("manifest.json")).unwrap()).unwrap();
    for key in ["seed", "runs", "dispersion_scale", "format", "config", "lander_sim_version", "columns"] {
        assert!(manifest.get(key).is_some(), "manifest.json lacks {key}");
    }
    std::fs::remove_dir_all(&d).ok();
}
