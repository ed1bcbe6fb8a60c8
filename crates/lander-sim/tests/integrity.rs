//! The integrity of campaign directories through the `montecarlo` binary: a directory whose
//! committed runs are damaged is never resumed (exit 2 naming the file, nothing written), a
//! manifest or checkpoint that does not parse is exit 2, `--verify` checks without flying, and
//! a second campaign on a directory that one is writing is exit 2.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_montecarlo"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lander-sim-integrity-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

/// A finished campaign of 12 runs in blocks of 4 (three checkpoints) in `dir`.
fn campaign(dir: &Path, format: &str, extra: &[&str]) -> Output {
    let mut c = bin();
    c.args([
        "--runs",
        "12",
        "--seed",
        "3",
        "--threads",
        "1",
        "--quiet",
        "--block-runs",
        "4",
        "--format",
        format,
    ]);
    c.args(extra).arg("--out").arg(dir);
    c.output().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file of `dir` (recursively) with its bytes, sorted by path.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.clone(), fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

fn committed_len(dir: &Path) -> u64 {
    let c: serde_json::Value =
        serde_json::from_slice(&fs::read(dir.join("checkpoint.json")).unwrap()).unwrap();
    c["runs_file_len"].as_u64().unwrap()
}

fn resume(dir: &Path, format: &str) -> Output {
    campaign(dir, format, &["--resume"])
}

#[test]
fn a_truncated_runs_csv_is_not_resumed() {
    let d = tmp("truncated");
    assert!(campaign(&d, "csv", &[]).status.success());
    let len = committed_len(&d);
    let f = fs::OpenOptions::new().write(true).open(d.join("runs.csv")).unwrap();
    f.set_len(100).unwrap();
    drop(f);
    let before = snapshot(&d);
    let out = resume(&d, "csv");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let msg = stderr(&out);
    assert!(msg.contains(&format!("runs.csv: holds 100 bytes, its checkpoint commits {len}")), "{msg}");
    assert_eq!(snapshot(&d), before, "a refused resume wrote into the directory");
    let v = bin().arg("--verify").arg(&d).output().unwrap();
    assert_eq!(v.status.code(), Some(2));
    assert!(stderr(&v).contains("holds 100 bytes"), "{}", stderr(&v));
    fs::remove_dir_all(&d).ok();
}

#[test]
fn a_changed_committed_byte_is_not_resumed() {
    let d = tmp("changed");
    assert!(campaign(&d, "csv", &[]).status.success());
    let path = d.join("runs.csv");
    let mut bytes = fs::read(&path).unwrap();
    let i = bytes.len() / 2;
    bytes[i] = if bytes[i] == b'1' { b'2' } else { b'1' };
    fs::write(&path, &bytes).unwrap();
    let out = resume(&d, "csv");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("changed after they were committed"), "{}", stderr(&out));
    fs::remove_dir_all(&d).ok();
}

#[test]
fn a_checkpoint_or_manifest_that_does_not_parse_is_exit_2_naming_it() {
    for file in ["checkpoint.json", "manifest.json"] {
        let d = tmp(&format!("parse-{file}"));
        assert!(campaign(&d, "csv", &[]).status.success());
        fs::write(d.join(file), b"{ not json").unwrap();
        let out = resume(&d, "csv");
        assert_eq!(out.status.code(), Some(2), "{file}: {}", stderr(&out));
        let msg = stderr(&out);
        assert!(msg.contains(file) && msg.contains("damaged campaign directory"), "{msg}");
        assert!(!msg.contains("cannot write"), "a read error reported as a write error: {msg}");
        fs::remove_dir_all(&d).ok();
    }
}

#[test]
fn verify_reports_an_intact_directory_and_refuses_a_row_appended_to_a_finished_one() {
    let d = tmp("verify");
    assert!(campaign(&d, "csv", &[]).status.success());
    let v = bin().arg("--verify").arg(&d).output().unwrap();
    assert!(v.status.success(), "{}", stderr(&v));
    let text = String::from_utf8_lossy(&v.stdout).into_owned();
    assert!(text.contains("intact; 12 of 12 runs committed"), "{text}");
    // A finished campaign has no block in flight: bytes past its runs are damage, which neither
    // --verify nor --resume accepts (the resume of a finished campaign included).
    let row = fs::read_to_string(d.join("runs.csv")).unwrap().lines().nth(3).unwrap().to_string() + "\n";
    let mut f = fs::OpenOptions::new().append(true).open(d.join("runs.csv")).unwrap();
    std::io::Write::write_all(&mut f, row.as_bytes()).unwrap();
    drop(f);
    let before = snapshot(&d);
    let v = bin().arg("--verify").arg(&d).output().unwrap();
    assert_eq!(v.status.code(), Some(2), "{}", stderr(&v));
    let past = format!("runs.csv: {} bytes past the 12 committed runs of a finished campaign", row.len());
    assert!(stderr(&v).contains(&past), "{}", stderr(&v));
    let out = resume(&d, "csv");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains(&past), "{}", stderr(&out));
    assert_eq!(snapshot(&d), before, "a refused resume wrote into the directory");
    let missing = bin().arg("--verify").arg(d.join("nowhere")).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
    fs::remove_dir_all(&d).ok();
}

#[test]
fn a_second_campaign_on_a_directory_being_written_is_exit_2() {
    let d = tmp("lock");
    let mut first = bin()
        .args(["--runs", "1000000", "--seed", "1", "--threads", "1", "--quiet", "--block-runs", "1", "--out"])
        .arg(&d)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !d.join("checkpoint.json").exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "the first campaign did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    let second = bin().args(["--runs", "5", "--seed", "2", "--quiet", "--out"]).arg(&d).output().unwrap();
    let busy = bin().arg("--verify").arg(&d).output().unwrap();
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(stderr(&second).contains("is being written by another campaign"), "{}", stderr(&second));
    let manifest: serde_json::Value =
        serde_json::from_slice(&fs::read(d.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["seed"], 1, "the second campaign wrote the manifest");
    assert!(busy.status.success(), "{}", stderr(&busy));
    let text = String::from_utf8_lossy(&busy.stdout).into_owned();
    assert!(text.contains("intact so far") && text.contains("being written by a campaign now"), "{text}");
    // The killed campaign's lock went with its process: the directory verifies, bytes past its
    // commit being the block in flight. The kill may land between a block's rows and its
    // commit, so those bytes are counted first: 13 more bytes are 13 more past the commit.
    let past = |text: &str| -> u64 {
        text.split(" bytes past the committed runs")
            .next()
            .filter(|head| head.len() < text.len())
            .and_then(|head| head.rsplit(|c: char| !c.is_ascii_digit()).next())
            .map_or(0, |n| n.parse().unwrap())
    };
    let out = bin().arg("--verify").arg(&d).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let in_flight = past(&String::from_utf8_lossy(&out.stdout));
    let mut f = fs::OpenOptions::new().append(true).open(d.join("runs.csv")).unwrap();
    std::io::Write::write_all(&mut f, b"7,partial row").unwrap();
    drop(f);
    let out = bin().arg("--verify").arg(&d).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(past(&text), in_flight + 13, "{text}");
    assert!(text.contains("incomplete"), "{text}");
    // A new campaign does not replace an unfinished one unless asked to.
    let before = snapshot(&d);
    let fresh = bin().args(["--runs", "3", "--seed", "2", "--quiet", "--out"]).arg(&d).output().unwrap();
    assert_eq!(fresh.status.code(), Some(2), "{}", stderr(&fresh));
    assert!(stderr(&fresh).contains("holds an unfinished campaign") && stderr(&fresh).contains("--force"));
    assert_eq!(snapshot(&d), before, "a refused campaign wrote into the directory");
    let fresh =
        bin().args(["--runs", "3", "--seed", "2", "--quiet", "--force", "--out"]).arg(&d).output().unwrap();
    assert!(fresh.status.success(), "no stale lock after kill -9: {}", stderr(&fresh));
    fs::remove_dir_all(&d).ok();
}

#[cfg(feature = "parquet")]
#[test]
fn a_missing_or_altered_parquet_part_is_not_resumed() {
    let d = tmp("parquet");
    assert!(campaign(&d, "parquet", &[]).status.success());
    let part = d.join("runs.parquet").join("part-0000000004.parquet");
    let mut bytes = fs::read(&part).unwrap();
    let i = bytes.len() / 2;
    bytes[i] ^= 0x55;
    fs::write(&part, &bytes).unwrap();
    let out = resume(&d, "parquet");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("part-0000000004.parquet: has CRC-32C"), "{}", stderr(&out));
    fs::remove_file(&part).unwrap();
    let out = resume(&d, "parquet");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("part-0000000004.parquet: missing"), "{}", stderr(&out));
    fs::remove_dir_all(&d).ok();
}

/// A tmpfs of `kib` KiB mounted at `dir` (as root), or `None` with the reason; under `CI=true`
/// a machine that cannot mount one fails the test instead.
fn small_filesystem(dir: &Path, kib: u32) -> Option<Mount> {
    fs::create_dir_all(dir).unwrap();
    let out =
        Command::new("mount").args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"]).arg(dir).output();
    match out {
        Ok(o) if o.status.success() => Some(Mount(dir.to_path_buf())),
        other => {
            let why = match other {
                Ok(o) => String::from_utf8_lossy(&o.stderr).into_owned(),
                Err(e) => e.to_string(),
            };
            assert!(
                std::env::var("CI").map_or(true, |v| v != "true"),
                "CI=true: the fault-injection test needs a tmpfs (run as root): {why}"
            );
            eprintln!("skipped: cannot mount a tmpfs (needs root): {why}");
            None
        }
    }
}

/// A mounted tmpfs, unmounted on drop.
struct Mount(PathBuf);

impl Mount {
    /// Frees space: the filesystem grows to `kib` KiB.
    fn grow(&self, kib: u32) {
        let ok = Command::new("mount")
            .args(["-o", &format!("remount,size={kib}k")])
            .arg(&self.0)
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "cannot remount the tmpfs");
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// Fills a small filesystem during a campaign: exit 1 naming the file and the OS error; once
/// space is freed, `--resume` completes a directory equal to an uninterrupted campaign's.
fn full_disk_then_resume(format: &str, runs_file: &str) {
    let args = |out: &Path, resume: bool| {
        let mut c = bin();
        c.args([
            "--runs",
            "400",
            "--seed",
            "9",
            "--threads",
            "2",
            "--quiet",
            "--block-runs",
            "20",
            "--format",
            format,
        ]);
        if resume {
            c.arg("--resume");
        }
        c.arg("--out").arg(out);
        c.output().unwrap()
    };
    let whole = tmp(&format!("whole-{format}"));
    assert!(args(&whole, false).status.success());
    let root = tmp(&format!("full-{format}"));
    let Some(mount) = small_filesystem(&root, 96) else { return };
    let d = root.join("campaign");
    let out = args(&d, false);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let msg = stderr(&out);
    assert!(msg.contains("No space left on device") && msg.contains(&root.display().to_string()), "{msg}");
    mount.grow(4096);
    let out = args(&d, true);
    assert!(out.status.success(), "{}", stderr(&out));
    let files = |dir: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        snapshot(&dir.join(runs_file))
            .into_iter()
            .map(|(p, b)| (p.strip_prefix(dir).unwrap().to_path_buf(), b))
            .collect()
    };
    let runs_of = |dir: &Path| {
        if format == "csv" {
            vec![(PathBuf::new(), fs::read(dir.join(runs_file)).unwrap())]
        } else {
            files(dir)
        }
    };
    assert!(
        runs_of(&d) == runs_of(&whole),
        "{format}: the resumed runs differ from the uninterrupted campaign's"
    );
    let summary = |dir: &Path| {
        let mut s: serde_json::Value =
            serde_json::from_slice(&fs::read(dir.join("summary.json")).unwrap()).unwrap();
        let o = s.as_object_mut().unwrap();
        o.remove("wall_time_s");
        o.remove("runs_per_s");
        // The checksum covers the wall time.
        o.remove("crc32c");
        s
    };
    assert_eq!(summary(&d), summary(&whole));
    drop(mount);
    fs::remove_dir_all(&root).ok();
    fs::remove_dir_all(&whole).ok();
}

#[test]
fn a_full_disk_during_a_csv_campaign_resumes_to_the_same_directory() {
    full_disk_then_resume("csv", "runs.csv");
}

#[cfg(feature = "parquet")]
#[test]
fn a_full_disk_during_a_parquet_campaign_resumes_to_the_same_directory() {
    full_disk_then_resume("parquet", "runs.parquet");
}

#[test]
fn from_dir_re_flies_a_run_with_the_manifests_parameters() {
    let d = tmp("from");
    let budget = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/error-budget.toml");
    let out = bin()
        .args(["--config", budget, "--error-scale", "3", "--runs", "40", "--seed", "1", "--quiet", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = fs::read_to_string(d.join("runs.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (success, index) = (
        header.iter().position(|c| *c == "success").unwrap(),
        header.iter().position(|c| *c == "index").unwrap(),
    );
    let failed: Vec<String> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|row| row[success] == "false")
        .map(|row| row[index].to_string())
        .collect();
    assert!(!failed.is_empty(), "40 runs at 3x the budget should hold a failure");
    let again = bin()
        .args(["--run-index", &failed[0], "--from"])
        .arg(&d)
        .arg("--out")
        .arg(d.join("rerun"))
        .output()
        .unwrap();
    assert!(again.status.success(), "{}", stderr(&again));
    let text = String::from_utf8_lossy(&again.stdout).into_owned();
    assert!(text.contains("error scale 3") && text.contains("FAILED"), "{text}");
    let clash = bin().args(["--run-index", "0", "--seed", "2", "--from"]).arg(&d).output().unwrap();
    assert_eq!(clash.status.code(), Some(2), "--from takes the seed from the manifest");
    fs::remove_dir_all(&d).ok();
}

/// Rewrites the JSON file at `path` with `edit` applied, its checksum left as it was: what a
/// hand edit or a flipped bit does.
fn edit_json(path: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let mut v: serde_json::Value = serde_json::from_slice(&fs::read(path).unwrap()).unwrap();
    edit(&mut v);
    fs::write(path, serde_json::to_vec(&v).unwrap()).unwrap();
}

/// `--verify` and `--resume` (with the campaign's own arguments) of `dir` are exit 2 naming
/// `file` and saying `what`, and write nothing.
fn refused(dir: &Path, format: &str, file: &str, what: &str) {
    let before = snapshot(dir);
    let v = bin().arg("--verify").arg(dir).output().unwrap();
    assert_eq!(v.status.code(), Some(2), "--verify: {}", stderr(&v));
    assert!(stderr(&v).contains(file) && stderr(&v).contains(what), "--verify: {}", stderr(&v));
    let out = resume(dir, format);
    assert_eq!(out.status.code(), Some(2), "--resume: {}", stderr(&out));
    assert!(stderr(&out).contains(file) && stderr(&out).contains(what), "--resume: {}", stderr(&out));
    assert_eq!(snapshot(dir), before, "a refused resume wrote into the directory");
}

const EDITED: &str = "changed after it was written";

#[test]
fn an_edited_checkpoint_manifest_or_summary_is_refused_naming_it() {
    type Edit = fn(&mut serde_json::Value);
    let cases: [(&str, &str, Edit, &str); 7] = [
        ("next_run", "checkpoint.json", |v| v["next_run"] = 8.into(), EDITED),
        ("soft", "checkpoint.json", |v| v["accumulator"]["soft"] = 11.into(), EDITED),
        (
            "crc-field",
            "checkpoint.json",
            |v| drop(v.as_object_mut().unwrap().remove("runs_file_crc32c")),
            EDITED,
        ),
        (
            "seal",
            "checkpoint.json",
            |v| drop(v.as_object_mut().unwrap().remove("crc32c")),
            "has no \"crc32c\"",
        ),
        ("seed", "manifest.json", |v| v["seed"] = 4.into(), EDITED),
        ("site", "manifest.json", |v| v["config"]["target"]["site_downrange_km"] = 400.0.into(), EDITED),
        ("mean", "summary.json", |v| v["touchdown"]["v_r"]["mean"] = (-0.6795).into(), EDITED),
    ];
    for (name, file, edit, what) in cases {
        let d = tmp(&format!("edit-{name}"));
        assert!(campaign(&d, "csv", &[]).status.success());
        edit_json(&d.join(file), edit);
        refused(&d, "csv", file, what);
        fs::remove_dir_all(&d).ok();
    }
}

#[test]
fn a_manifest_whose_configuration_does_not_deserialize_is_refused() {
    use lander_sim::output::sealed::Sealed;
    let d = tmp("bad-config");
    assert!(campaign(&d, "csv", &[]).status.success());
    let path = d.join("manifest.json");
    let mut v: serde_json::Value = serde_json::from_slice(&fs::read(&path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("crc32c");
    o["config"]["vehicle"]["thrust"] = "strong".into();
    // Sealed again: the checksum matches, the content is what is wrong.
    fs::write(&path, Sealed::of(&v).unwrap().to_bytes(true)).unwrap();
    let out = bin().arg("--verify").arg(&d).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("manifest.json: its config is not a configuration"), "{}", stderr(&out));
    fs::remove_dir_all(&d).ok();
}

#[test]
fn a_deleted_checkpoint_is_damage_not_zero_runs_committed() {
    let d = tmp("no-checkpoint");
    assert!(campaign(&d, "csv", &[]).status.success());
    fs::remove_file(d.join("checkpoint.json")).unwrap();
    refused(&d, "csv", "checkpoint.json", "missing, while runs.csv holds");
    fs::remove_dir_all(&d).ok();
}

/// Campaign A (seed 3) finished, then campaign B (seed 4) in the same directory: A's summary is
/// never taken for B's, and B killed before its summary is written resumes to its own.
#[test]
fn an_old_summary_never_passes_for_the_new_campaigns() {
    let d = tmp("old-summary");
    assert!(campaign(&d, "csv", &[]).status.success());
    let a = fs::read(d.join("summary.json")).unwrap();
    let b_args = ["--seed", "4"];
    let b = |extra: &[&str]| {
        let mut c = bin();
        c.args(["--runs", "12", "--threads", "1", "--quiet", "--block-runs", "4"]).args(b_args).args(extra);
        c.arg("--out").arg(&d).output().unwrap()
    };
    assert!(b(&[]).status.success());
    let b_summary = fs::read(d.join("summary.json")).unwrap();
    // A's summary where B's should be: another campaign's.
    fs::write(d.join("summary.json"), &a).unwrap();
    let v = bin().arg("--verify").arg(&d).output().unwrap();
    assert_eq!(v.status.code(), Some(2), "{}", stderr(&v));
    assert!(stderr(&v).contains("summary.json: the summary of another campaign"), "{}", stderr(&v));
    let out = b(&["--resume"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    // B killed as it writes its summary: no summary.json (a new campaign removes the old one
    // first, and the summary is renamed into place whole), a partial temporary file.
    fs::remove_file(d.join("summary.json")).unwrap();
    fs::write(d.join(".summary.json.tmp"), &b_summary[..40]).unwrap();
    let v = bin().arg("--verify").arg(&d).output().unwrap();
    assert!(v.status.success(), "{}", stderr(&v));
    assert!(String::from_utf8_lossy(&v.stdout).contains("no summary.json yet"));
    assert!(b(&["--resume"]).status.success());
    let summary = |bytes: &[u8]| -> serde_json::Value {
        let v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
        v["touchdown"]["v_r"].clone()
    };
    assert_eq!(summary(&fs::read(d.join("summary.json")).unwrap()), summary(&b_summary));
    assert_ne!(summary(&a), summary(&b_summary));
    fs::remove_dir_all(&d).ok();
}

#[test]
fn a_new_campaign_leaves_nothing_of_the_old_one_and_out_must_be_a_directory() {
    let d = tmp("switch");
    assert!(campaign(&d, "csv", &[]).status.success());
    assert!(campaign(&d, "parquet", &[]).status.success());
    assert!(!d.join("runs.csv").exists(), "the CSV campaign's runs left beside the Parquet one's");
    // The other format's runs beside the campaign's are damage.
    fs::write(d.join("runs.csv"), b"index\n0\n").unwrap();
    refused(&d, "parquet", "runs.csv", "another campaign's runs");
    let file = d.join("runs.csv");
    let out = bin().args(["--runs", "1", "--quiet", "--out"]).arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("runs.csv: not a directory"), "{}", stderr(&out));
    fs::remove_dir_all(&d).ok();
}

#[cfg(feature = "parquet")]
#[test]
fn a_stray_parquet_part_is_refused_naming_it() {
    let d = tmp("stray");
    assert!(campaign(&d, "parquet", &[]).status.success());
    let parts = d.join("runs.parquet");
    fs::copy(parts.join("part-0000000004.parquet"), parts.join("copy-of-4.parquet")).unwrap();
    refused(&d, "parquet", "copy-of-4.parquet", "not a part its checkpoint commits");
    fs::remove_dir_all(&d).ok();
}
