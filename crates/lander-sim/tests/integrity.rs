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
fn verify_reports_an_intact_directory_and_the_block_in_flight() {
    let d = tmp("verify");
    assert!(campaign(&d, "csv", &[]).status.success());
    let v = bin().arg("--verify").arg(&d).output().unwrap();
    assert!(v.status.success(), "{}", stderr(&v));
    let text = String::from_utf8_lossy(&v.stdout).into_owned();
    assert!(text.contains("intact; 12 of 12 runs committed"), "{text}");
    // Bytes past the committed prefix are a block in flight, not damage; a resume drops them.
    let mut f = fs::OpenOptions::new().append(true).open(d.join("runs.csv")).unwrap();
    std::io::Write::write_all(&mut f, b"7,partial row").unwrap();
    drop(f);
    let v = bin().arg("--verify").arg(&d).output().unwrap();
    assert!(v.status.success(), "{}", stderr(&v));
    assert!(String::from_utf8_lossy(&v.stdout).contains("13 bytes past the committed runs"));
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
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(stderr(&second).contains("is being written by another campaign"), "{}", stderr(&second));
    let manifest: serde_json::Value =
        serde_json::from_slice(&fs::read(d.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["seed"], 1, "the second campaign wrote the manifest");
    // The killed campaign's lock went with its process: the directory resumes.
    let out = bin().arg("--verify").arg(&d).output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let fresh = bin().args(["--runs", "3", "--seed", "2", "--quiet", "--out"]).arg(&d).output().unwrap();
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
