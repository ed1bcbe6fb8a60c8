//! The `montecarlo` binary: outputs, determinism across threads, and exit code 2 with one clear
//! message for bad arguments or configurations.

use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_montecarlo"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("montecarlo-cli-{}-{name}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

#[test]
fn writes_summary_and_runs_and_the_same_bytes_on_one_and_two_threads() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    let out1 = run(&["--runs", "6", "--seed", "4", "--threads", "1", "--out", a.to_str().unwrap()]);
    assert!(out1.status.success(), "{}", String::from_utf8_lossy(&out1.stderr));
    let stdout = String::from_utf8_lossy(&out1.stdout);
    assert!(
        stdout.contains("Table 1") && stdout.contains("Table 2") && stdout.contains("-0.6030"),
        "{stdout}"
    );
    let out2 =
        run(&["--runs", "6", "--seed", "4", "--threads", "2", "--quiet", "--out", b.to_str().unwrap()]);
    assert!(out2.status.success());
    assert!(out2.stdout.is_empty(), "--quiet prints nothing");
    let csv1 = std::fs::read(a.join("runs.csv")).unwrap();
    assert_eq!(csv1, std::fs::read(b.join("runs.csv")).unwrap());
    let text = String::from_utf8(csv1).unwrap();
    assert_eq!(text.lines().count(), 7);
    assert!(text.starts_with("index,r0,"));

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    for key in ["runs", "seed", "soft_touchdowns", "failed_runs", "success_ci95", "wall_time_s", "runs_per_s"]
    {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    for key in ["v_r", "v_t_rel", "tilt_deg", "rate_deg_s", "time_of_flight_s", "propellant_kg"] {
        let s = &summary["touchdown"][key];
        for stat in ["mean", "std", "min", "max"] {
            assert!(s[stat].is_number(), "touchdown.{key}.{stat}");
        }
    }
    assert_eq!(summary["pads"].as_array().unwrap().len(), 4);
    assert_eq!(summary["runs"], 6);
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

#[test]
fn run_index_writes_the_full_history_of_that_run() {
    let d = tmp("hist");
    let out = run(&["--run-index", "3", "--seed", "4", "--out", d.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(d.join("history_3.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "t,phase,altitude,v_r,v_t_rel,psi,psi_c,rate,torque,main_engine,jet_mode,mass,xi,measured_altitude,measured_v_r,site_downrange,site_given_up"
    );
    assert!(text.lines().count() > 5000);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn bad_arguments_and_configs_exit_2_with_one_clear_message() {
    let d = tmp("bad");
    std::fs::create_dir_all(&d).unwrap();
    let unknown = d.join("unknown.toml");
    std::fs::write(&unknown, "[vehicle]\nthrust_newtons = 10.0\n").unwrap();
    let negative = d.join("negative.toml");
    std::fs::write(&negative, "[vehicle]\nmass = -3.0\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--runs".into(), "0".into()], "--runs"),
        (vec!["--runs".into(), "ten".into()], "--runs"),
        (vec!["--runs".into(), "18446744073709551615".into()], "1..=1000000000"),
        (vec!["--runs".into(), "18446744073709551616".into()], "--runs"),
        (vec!["--runs".into(), "1000000000000".into()], "1..=1000000000"),
        (vec!["--runs".into(), "1000000001".into()], "1..=1000000000"),
        (vec!["--threads".into(), "0".into()], "--threads"),
        (vec!["--dispersion-scale".into(), "-1".into()], "--dispersion-scale"),
        (vec!["--dispersion-scale".into(), "nan".into()], "--dispersion-scale"),
        (vec!["--config".into(), d.join("missing.toml").display().to_string()], "missing.toml"),
        (vec!["--config".into(), unknown.display().to_string()], "thrust_newtons"),
        (vec!["--config".into(), negative.display().to_string()], "vehicle.mass"),
        (vec!["--frobnicate".into()], "--frobnicate"),
    ];
    for (args, needle) in cases {
        let out = bin().args(&args).arg("--out").arg(d.join("out")).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn print_config_round_trips() {
    let out = run(&["--print-config"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(lander_sim::Config::from_toml_str(&text).unwrap(), lander_sim::Config::default());
}

/// `--paper-rules` starts from `Config::paper_rules()`, and a `--config` file changes fields of
/// it (the ablation's "all four off" and its variations).
#[test]
fn paper_rules_start_from_the_papers_literal_rules() {
    let out = run(&["--paper-rules", "--print-config"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(lander_sim::Config::from_toml_str(&text).unwrap(), lander_sim::Config::paper_rules());
    let d = tmp("rules");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("lever.toml");
    std::fs::write(&file, "[phase_b]\npad_lever = 1.0\n").unwrap();
    let out = bin().args(["--paper-rules", "--print-config", "--config"]).arg(&file).output().unwrap();
    let cfg = lander_sim::Config::from_toml_str(&String::from_utf8(out.stdout).unwrap()).unwrap();
    let mut want = lander_sim::Config::paper_rules();
    want.phase_b.pad_lever = 1.0;
    assert_eq!(cfg, want);
    std::fs::remove_dir_all(&d).ok();
}

/// A failed write is exit 1 naming the file and the OS error, never a silent success. (The
/// temporary files of the checkpoint and the summary, which a new campaign does not remove, are
/// made /dev/full; runs.csv is filled on a tmpfs in tests/integrity.rs.)
#[cfg(target_os = "linux")]
#[test]
fn a_failed_write_exits_1_naming_the_file() {
    for (file, args) in [
        (".checkpoint.json.tmp", vec!["--runs", "2"]),
        (".summary.json.tmp", vec!["--runs", "2"]),
        ("history_1.csv", vec!["--run-index", "1"]),
    ] {
        let d = tmp(&format!("full-{file}"));
        std::fs::create_dir_all(&d).unwrap();
        std::os::unix::fs::symlink("/dev/full", d.join(file)).unwrap();
        let out = bin().args(&args).arg("--quiet").arg("--out").arg(&d).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{file}: {stderr}");
        assert!(stderr.contains(file) && stderr.contains("No space left on device"), "{file}: {stderr}");
        std::fs::remove_dir_all(&d).ok();
    }
    let out = run(&["--runs", "1", "--out", "/dev/null/out"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/dev/null/out"));
}

/// `montecarlo | head -1`: the reader goes away; the campaign's files are written and the CLI
/// ends quietly with exit 0.
#[test]
fn a_closed_stdout_ends_quietly_with_the_files_written() {
    for args in [vec!["--runs", "3"], vec!["--run-index", "2"], vec!["--print-config"]] {
        let d = tmp("pipe");
        let mut child = bin()
            .args(&args)
            .arg("--out")
            .arg(&d)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
        if args[0] == "--runs" {
            let csv = std::fs::read_to_string(d.join("runs.csv")).unwrap();
            assert_eq!(csv.lines().count(), 4);
            assert!(d.join("summary.json").exists());
        }
        if args[0] == "--run-index" {
            assert!(d.join("history_2.csv").exists());
        }
        std::fs::remove_dir_all(&d).ok();
    }
}

/// `--run-index I --fsw-log` writes `fsw_log_I.csv` beside the history: the log that
/// `fly_run_logged` records, which replays bit for bit; `--fsw-log` alone is a usage error.
#[test]
fn fsw_log_writes_every_flight_computer_call_of_the_run() {
    let d = tmp("fsw");
    let out = run(&["--run-index", "7", "--seed", "1", "--fsw-log", "--out", d.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("fsw_log_7.csv (3968 flight-computer calls)"));
    let text = std::fs::read_to_string(d.join("fsw_log_7.csv")).unwrap();
    let (_, log) = lander_sim::fly_run_logged(&lander_sim::Config::default(), 1, 7, 1.0).unwrap();
    let mut fresh = Vec::new();
    lander_sim::fsw_log::write_fsw_log(&mut fresh, &log).unwrap();
    assert!(text.as_bytes() == fresh.as_slice(), "the CLI writes the library's log");
    assert_eq!(lander_sim::fsw_log::replay(&text).unwrap().calls.iter().sum::<usize>(), 3968);
    assert!(d.join("history_7.csv").exists());
    let alone = bin().args(["--fsw-log", "--out"]).arg(d.join("alone")).output().unwrap();
    assert_eq!(alone.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&alone.stderr).contains("--run-index"));
    std::fs::remove_dir_all(&d).ok();
}
