//! Software-in-the-loop replay: the log of every flight-computer call of a run, fed to a fresh
//! flight computer, gives every output again bit for bit; and the committed log of run 7 of the
//! paper's campaign (replayed by the C program `examples/c/replay.c`) is still what this build
//! records.

use lander_sim::fsw_log::{
    self, COLUMN_TYPES, COLUMNS, ColumnType, FswLog, LogCell, log_rows, replay, write_fsw_log,
};
use lander_sim::{Config, fly_run, fly_run_logged};

fn text(log: &FswLog) -> String {
    let mut out = Vec::new();
    write_fsw_log(&mut out, log).unwrap();
    String::from_utf8(out).unwrap()
}

/// The run flown with a log is the run flown without one, and its log replays bit for bit on a
/// fresh flight computer built from the parameters the log records.
#[test]
fn a_logged_run_replays_bit_for_bit() {
    for cfg in [Config::default(), Config::paper_rules()] {
        let (flight, log) = fly_run_logged(&cfg, 1, 7, 1.0).unwrap();
        assert_eq!(flight.record, fly_run(&cfg, 1, 7, 1.0, false).unwrap().record, "logging changes nothing");
        assert!(flight.record.success);
        let summary = replay(&text(&log)).unwrap_or_else(|e| panic!("replay: {e}"));
        assert_eq!(summary.params, fsw_log::PARAMS.iter().filter(|p| !p.optional).count());
        assert_eq!(summary.calls.iter().sum::<usize>(), log.calls.len());
        let solves = flight.record.guidance_solves as usize;
        assert!(
            summary.calls[0] >= solves && summary.calls[1] > 10 && summary.calls[2] > 3000,
            "{summary:?}"
        );
        assert!(summary.values > 10 * log.calls.len() / 2, "{summary:?}");
    }
}

/// A replay compares for real: one changed output digit, or one changed parameter, is found and
/// named.
#[test]
fn a_replay_finds_a_changed_output_or_parameter() {
    let (_, log) = fly_run_logged(&Config::default(), 1, 7, 1.0).unwrap();
    let good = text(&log);
    let lines: Vec<&str> = good.lines().collect();
    let first_control = lines.iter().position(|l| l.starts_with("control,")).unwrap();
    let mut changed: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    // The torque of the first control cycle, one ulp away.
    let cells: Vec<&str> = lines[first_control].split(',').collect();
    let torque_col = fsw_log::COLUMNS.iter().position(|c| *c == "c_torque").unwrap();
    let torque: f64 = cells[torque_col].parse().unwrap();
    let mut new_cells: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
    new_cells[torque_col] = f64::from_bits(torque.to_bits() + 1).to_string();
    changed[first_control] = new_cells.join(",");
    let e = replay(&(changed.join("\n") + "\n")).unwrap_err();
    assert!(e.contains(&format!("line {}", first_control + 1)) && e.contains("c_torque"), "{e}");

    let param = good.replace("#param,control.gamma,100\n", "#param,control.gamma,101\n");
    assert_ne!(param, good);
    let e = replay(&param).unwrap_err();
    assert!(e.contains("column"), "{e}");
    let missing = good.replace("#param,control.gamma,100\n", "");
    assert!(replay(&missing).unwrap_err().contains("control.gamma"));
}

/// Panics unless `committed` (the file `file` of the repository) equals `fresh`, a recording of
/// the same run now: the first line that differs, and the command that regenerates the file.
fn assert_is_fresh(file: &str, committed: &str, fresh: &str, regenerate: &str) {
    if committed != fresh {
        let line = committed.lines().zip(fresh.lines()).position(|(a, b)| a != b);
        panic!(
            "{file} no longer matches a fresh recording (first difference at line {}): the flight \
             software or the simulator behaves differently. If the change is intended, regenerate \
             the log and commit it:\n  {regenerate}",
            line.map_or_else(|| "the end".to_string(), |l| (l + 1).to_string())
        );
    }
}

/// `tests/data/fsw_log_7.csv`, the log the C program replays, is a fresh recording of run 7 of
/// the paper's campaign (seed 1, this project's default configuration), byte for byte.
#[test]
fn the_committed_log_is_a_fresh_recording() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/fsw_log_7.csv");
    let committed = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let (_, log) = fly_run_logged(&Config::default(), 1, 7, 1.0).unwrap();
    let fresh = text(&log);
    assert_is_fresh(
        "tests/data/fsw_log_7.csv",
        &committed,
        &fresh,
        "cargo run --release --bin montecarlo -- --run-index 7 --seed 1 --fsw-log --quiet --out target/fsw && cp target/fsw/fsw_log_7.csv tests/data/fsw_log_7.csv",
    );
    replay(&committed).unwrap();
}

/// `tests/data/fsw_log_budget_3.csv`, the format-2 log the C program replays, is a fresh
/// recording of run 3 of seed 1 with `configs/error-budget.toml`, byte for byte.
#[test]
fn the_committed_budget_log_is_a_fresh_recording() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/fsw_log_budget_3.csv");
    let committed = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let budget = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/error-budget.toml");
    let cfg = Config::from_toml_file(std::path::Path::new(budget)).unwrap();
    let (_, log) = fly_run_logged(&cfg, 1, 3, 1.0).unwrap();
    let fresh = text(&log);
    assert_is_fresh(
        "tests/data/fsw_log_budget_3.csv",
        &committed,
        &fresh,
        "cargo run --release --bin montecarlo -- --config configs/error-budget.toml --run-index 3 --seed 1 --fsw-log --quiet --out target/fsw && cp target/fsw/fsw_log_3.csv tests/data/fsw_log_budget_3.csv",
    );
    assert!(committed.starts_with(fsw_log::TITLE_2));
    replay(&committed).unwrap();
}

/// A run with the error budget (the thrust estimator on, the known delays and the knowledge
/// margin in the flight software) logs format 2, with its accelerometer samples and its
/// parameters beyond format 1, and replays bit for bit.
#[test]
fn a_run_with_the_error_budget_logs_format_2_and_replays() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/error-budget.toml");
    let cfg = Config::from_toml_file(std::path::Path::new(path)).unwrap();
    let (flight, log) = fly_run_logged(&cfg, 1, 3, 1.0).unwrap();
    assert_eq!(flight.record, fly_run(&cfg, 1, 3, 1.0, false).unwrap().record, "logging changes nothing");
    let text = text(&log);
    assert!(text.starts_with(fsw_log::TITLE_2), "{}", &text[..80]);
    for name in ["phase_b.ignition_delay", "phase_b.knowledge.sigmas", "thrust_estimation.time_constant"] {
        assert!(text.contains(&format!("#param,{name},")), "{name} is not in the log");
    }
    let summary = replay(&text).unwrap_or_else(|e| panic!("replay: {e}"));
    assert!(summary.calls[3] > 3000, "{summary:?}");
    assert_eq!(summary.calls.iter().sum::<usize>(), log.calls.len());
    // The accelerometer samples reach the flight computer. The first (t = 0.1 s) is the
    // ignition's cycle: 1% off, it changes the identified ignition delay, which only phase (b)
    // uses. The second is a cycle of the burning engine: 1% off, it changes the thrust
    // estimate, and the next phase (a) solve's outputs no longer match.
    let samples: Vec<usize> =
        text.lines().enumerate().filter(|(_, l)| l.starts_with("accelerometer,")).map(|(i, _)| i).collect();
    let perturbed = |line: usize| {
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut cells: Vec<String> = lines[line].split(',').map(str::to_string).collect();
        let f: f64 = cells[fsw_log::FORMAT_1_COLUMNS].parse().unwrap();
        assert!(f > 1.0, "line {line}: the engine burns, {f}");
        cells[fsw_log::FORMAT_1_COLUMNS] = (f * 1.01).to_string();
        lines[line] = cells.join(",");
        replay(&(lines.join("\n") + "\n")).unwrap_err()
    };
    let e = perturbed(samples[0]);
    assert!(e.contains("column `b_"), "{e}");
    let e = perturbed(samples[1]);
    assert!(e.contains("column `a_"), "{e}");
}

/// A descent to a landing site (configs/pinpoint.toml, with the reference error budget (its
/// `[target]` replaced by configs/pinpoint.toml's: one coast) and with the optimal law) logs
/// format 4: its `#site` lines, the coast samples and control cycles before ignition, the
/// problem each phase (a) sample solved (the site's, then the free-range finish within the site
/// horizon), and the site hold of phase (b); it replays bit for bit. A changed site parameter is
/// found, and so is a sample said to solve another problem; the same log cut to format 3 still
/// replays.
#[test]
fn a_site_run_logs_format_4_and_replays() {
    let pinpoint = Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap();
    let budget = include_str!("../../../configs/error-budget.toml");
    let mut with_budget = Config::from_toml_str(budget).unwrap();
    with_budget.target = pinpoint.target.clone();
    let mut optimal = pinpoint.clone();
    optimal.phase_a.guidance = gnc_core::GuidanceLaw::Optimal;
    let mut finishes = 0;
    for cfg in [pinpoint, with_budget, optimal] {
        let (flight, log) = fly_run_logged(&cfg, 1, 3, 1.0).unwrap();
        assert_eq!(flight.record, fly_run(&cfg, 1, 3, 1.0, false).unwrap().record, "logging changes nothing");
        let text = text(&log);
        assert!(text.starts_with(fsw_log::TITLE_4), "{}", &text[..80]);
        let summary = replay(&text).unwrap_or_else(|e| panic!("replay: {e}"));
        let problems: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with("phase_a,") && l.contains(",ok,"))
            .map(|l| l.rsplit(',').next().unwrap())
            .collect();
        let first_free = problems.iter().position(|&p| p == "free_range").unwrap_or(problems.len());
        assert!(first_free > 0 && problems[..first_free].iter().all(|&p| p == "site"), "{problems:?}");
        assert!(problems[first_free..].iter().all(|&p| p == "free_range"), "{problems:?}");
        finishes += usize::from(first_free < problems.len());
        let line = text.lines().find(|l| l.starts_with("phase_a,") && l.ends_with(",site")).unwrap();
        let e =
            replay(&text.replacen(line, &format!("{},free_range", &line[..line.len() - 5]), 1)).unwrap_err();
        assert!(e.contains("column `a_problem` recorded `free_range`, replayed `site`"), "{e}");
        let format_3: String = text
            .lines()
            .map(|l| match l {
                l if l == fsw_log::TITLE_4 => fsw_log::TITLE_3.to_string(),
                l if l.starts_with('#') => l.to_string(),
                l => l[..l.rfind(',').unwrap()].to_string(),
            })
            .map(|l| l + "\n")
            .collect();
        assert_eq!(replay(&format_3).unwrap().calls, summary.calls, "a log of format 3 replays");
        assert_eq!(summary.calls.iter().sum::<usize>(), log.calls.len());
        // Coast samples every 5 s until ignition, and a control cycle every 0.1 s of it.
        let coast = flight.record.coast_s.unwrap();
        assert_eq!(summary.calls[4], (coast / cfg.phase_a.dt).floor() as usize + 1, "{summary:?} {coast}");
        assert!(summary.calls[5] as f64 >= coast / cfg.pwm.duty_cycle - 1.0, "{summary:?}");
        assert!(text.contains("\ncoast,") && text.contains(",ignite,site_in_reach,"), "no ignition line");
        let xi_0 = text.lines().find(|l| l.starts_with("#site,site.xi_0,")).unwrap();
        let e = replay(&text.replace(xi_0, "#site,site.xi_0,0.25")).unwrap_err();
        assert!(e.contains("column"), "{e}");
    }
    // The ideal world's flat and optimal laws finish free range within the site horizon; with
    // the budget's errors and the site alone the finish check gives the site up at 285.6 s (the
    // finish would turn the thrust by 107 deg: without the check the run diverges at 405.6 s)
    // and phase (a) flies free range from there.
    assert_eq!(finishes, 3);
}

/// A raise of a latest ignition (model §13.4): run 2499 of seed 1 of configs/pinpoint.toml, a
/// start sinking at 139 m/s that raises for 40 s, coasts again and lands at the site. Its log
/// holds the raise's phase (a) samples, the cut and the second coast, and replays bit for bit;
/// a changed raise parameter is found.
#[test]
fn a_raise_logs_and_replays() {
    let cfg = Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap();
    let (flight, log) = fly_run_logged(&cfg, 1, 2499, 1.0).unwrap();
    assert!(flight.record.raise_s.is_some_and(|s| s > 0.0), "{:?}", flight.record.raise_s);
    let text = text(&log);
    let summary = replay(&text).unwrap_or_else(|e| panic!("replay: {e}"));
    assert_eq!(summary.calls.iter().sum::<usize>(), log.calls.len());
    assert!(text.contains(",ignite,latest_ignition,") && text.contains(",coast,"), "no raise in the log");
    let max_s = text.lines().find(|l| l.starts_with("#site,ignition.raise_burn.max_s,")).unwrap();
    let e = replay(&text.replace(max_s, "#site,ignition.raise_burn.max_s,5")).unwrap_err();
    assert!(e.contains("column"), "{e}");
}

/// `tests/data/fsw_log_recoast_3.csv`, the C program's log of a mid-course coast (model §13.4):
/// run 3 of seed 1 with the error budget, its site settings and the site of `configs/pinpoint-errors.toml`
/// (the flat law, the C interface's), a fresh recording byte for byte. It holds a phase (a) sample that cuts the
/// engine, the coast samples that follow and the second ignition.
#[test]
fn the_committed_recoast_log_is_a_fresh_recording() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/fsw_log_recoast_3.csv");
    let committed = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let toml = [
        include_str!("../../../configs/error-budget.toml"),
        include_str!("../../../configs/pinpoint-errors.toml"),
    ]
    .concat();
    let cfg = Config::from_toml_str(&toml).unwrap();
    let (flight, log) = fly_run_logged(&cfg, 1, 3, 1.0).unwrap();
    assert!(flight.record.recoast_s.is_some() && flight.record.success, "{:?}", flight.record);
    let fresh = text(&log);
    assert_is_fresh(
        "tests/data/fsw_log_recoast_3.csv",
        &committed,
        &fresh,
        "cat configs/error-budget.toml configs/pinpoint-errors.toml > target/recoast.toml && cargo run --release --bin montecarlo -- --config target/recoast.toml --run-index 3 --seed 1 --fsw-log --quiet --out target/fsw && cp target/fsw/fsw_log_3.csv tests/data/fsw_log_recoast_3.csv",
    );
    let phase_a_coast =
        committed.lines().filter(|l| l.starts_with("phase_a,") && l.contains(",ok,coast,")).count();
    assert_eq!(phase_a_coast, 1, "one phase (a) sample cuts the engine");
    assert_eq!(committed.matches(",ignite,").count(), 2, "two ignitions");
    replay(&committed).unwrap();
}

/// `tests/data/fsw_log_raise_9461.csv`, the C program's log of a raise (model §13.4): run 9461
/// of seed 1 with `configs/pinpoint.toml`, a start sinking at 110 m/s whose coast would reach
/// the floor before the site, a fresh recording byte for byte. It holds the raise ahead's
/// ignition, the raise's phase (a) samples (the last at the raise's end, between the grid's),
/// the cut, the second coast and the ignition for the site.
#[test]
fn the_committed_raise_log_is_a_fresh_recording() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/fsw_log_raise_9461.csv");
    let committed = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let cfg = Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap();
    let (flight, log) = fly_run_logged(&cfg, 1, 9461, 1.0).unwrap();
    let r = &flight.record;
    assert!(r.success && r.raise_s.is_some() && r.miss_m.is_some_and(|m| m.abs() < 5.0), "{r:?}");
    let fresh = text(&log);
    assert_is_fresh(
        "tests/data/fsw_log_raise_9461.csv",
        &committed,
        &fresh,
        "cargo run --release --bin montecarlo -- --config configs/pinpoint.toml --run-index 9461 --seed 1 --fsw-log --quiet --out target/fsw && cp target/fsw/fsw_log_9461.csv tests/data/fsw_log_raise_9461.csv",
    );
    assert!(committed.contains(",ignite,raise,") && committed.contains(",ignite,site_in_reach,"));
    let cut = committed.lines().filter(|l| l.starts_with("phase_a,") && l.contains(",ok,coast,")).count();
    assert_eq!(cut, 1, "one phase (a) sample, the raise's end, cuts the engine");
    replay(&committed).unwrap();
}

/// `tests/data/fsw_log_site_3.csv`, the format-3 log the C program replays (the site target,
/// the coast before ignition, phase (b) at its time), is a fresh recording of run 3 of seed 1
/// with `configs/pinpoint.toml`, byte for byte.
#[test]
fn the_committed_site_log_is_a_fresh_recording() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/fsw_log_site_3.csv");
    let committed = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let cfg = Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap();
    let (_, log) = fly_run_logged(&cfg, 1, 3, 1.0).unwrap();
    let fresh = text(&log);
    assert_is_fresh(
        "tests/data/fsw_log_site_3.csv",
        &committed,
        &fresh,
        "cargo run --release --bin montecarlo -- --config configs/pinpoint.toml --run-index 3 --seed 1 --fsw-log --quiet --out target/fsw && cp target/fsw/fsw_log_3.csv tests/data/fsw_log_site_3.csv",
    );
    assert!(committed.starts_with(fsw_log::TITLE_4));
    replay(&committed).unwrap();
}

#[test]
fn every_cell_of_a_logged_run_has_its_columns_type() {
    let mut cfg = Config::default();
    cfg.thrust_estimation.time_constant = 0.5; // accelerometer calls too (format 2)
    let (_, log) = fly_run_logged(&cfg, 1, 0, 1.0).unwrap();
    // A descent to a site: the coast samples (format 3).
    cfg.target.site_downrange_km = Some(395.0);
    let (_, site_log) = fly_run_logged(&cfg, 1, 0, 1.0).unwrap();
    let mut seen = [false; COLUMNS.len()];
    for row in log_rows(&log).chain(log_rows(&site_log)) {
        for (j, cell) in row.iter().enumerate() {
            let ok = match (cell, COLUMN_TYPES[j]) {
                (LogCell::F64(_), ColumnType::Float)
                | (LogCell::Int(_), ColumnType::Int)
                | (LogCell::Text(_), ColumnType::Text) => true,
                (LogCell::Empty, _) => continue,
                _ => false,
            };
            assert!(ok, "column {}: {cell:?}", COLUMNS[j]);
            seen[j] = true;
        }
    }
    assert_eq!(log_rows(&log).count(), log.calls.len());
    assert_eq!(log_rows(&site_log).count(), site_log.calls.len());
    let unseen: Vec<_> = COLUMNS.iter().zip(seen).filter(|(_, s)| !s).map(|(c, _)| *c).collect();
    assert!(unseen.is_empty(), "never written: {unseen:?}");
}
