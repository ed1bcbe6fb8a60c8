//! The campaign report: the paper's Tables 1 and 2 beside this campaign's numbers, and the files
//! of a campaign directory.

use std::fmt::Write as _;
use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::campaign::montecarlo::Campaign;
use crate::campaign::stats::{SITE_MISS_BOUND_M, SiteStats, Stats, Summary};
use crate::flight::fsw_log::{FswLog, write_fsw_log};
use crate::flight::record::{HistoryRow, RunRecord};
use crate::output::fs::{ignore_unsupported_sync, path_error};
use crate::output::table::{HISTORY_COLUMNS, RUN_COLUMNS, write_csv, write_csv_header, write_csv_rows};

/// The paper's Table 1: (quantity, unit, mean error, std).
pub const PAPER_TABLE_1: [(&str, &str, f64, f64); 5] = [
    ("v_r,f", "m/s", -0.603, 0.182),
    ("v_t,R,f", "m/s", 1.14e-2, 5.86e-2),
    ("psi_f err", "deg", -2.82e-3, 0.195),
    ("psi'_f", "deg/s", 1.29e-2, 0.385),
    ("t_f", "s", 378.3, 5.8),
];

/// The paper's Table 2: per pad (mean v_r,f, std v_r,f, mean v_t,R,f, std v_t,R,f).
pub const PAPER_TABLE_2: [(f64, f64, f64, f64); 4] = [
    (-0.603, 0.182, 1.12e-2, 5.84e-2),
    (-0.603, 0.182, 1.12e-2, 5.84e-2),
    (-0.603, 0.184, 1.12e-2, 5.85e-2),
    (-0.603, 0.181, 1.12e-2, 5.84e-2),
];

fn cell(s: Option<Stats>, f: impl Fn(&Stats) -> f64) -> String {
    s.map(|s| format!("{:>10.4}", f(&s))).unwrap_or_else(|| format!("{:>10}", "-"))
}

/// The failed runs the report names (the smallest indices; summary.json lists more).
pub const FAILED_RUNS_SHOWN: usize = 10;

/// Text tables in the layout of the paper's Tables 1 and 2, with the paper's values beside
/// (labelled as the paper's vehicle: they are what the paper reports for its lander and
/// scenario, whatever the configuration flown).
pub fn tables(summary: &Summary) -> String {
    let mut out = String::new();
    let t = &summary.touchdown;
    // With a site the paper's t_f is the powered descent, from ignition (the coast is apart).
    let t_f = summary.site.as_ref().map_or(t.time_of_flight_s, |s| s.powered_descent_s);
    let ours = [t.v_r, t.v_t_rel, t.tilt_deg, t.rate_deg_s, t_f];
    let _ = writeln!(
        out,
        "Table 1: touchdown statistics, {} of {} runs touched down ({} soft)",
        summary.touchdowns, summary.runs, summary.soft_touchdowns
    );
    let _ = writeln!(out, "(\"paper\": the paper's Table 1, for the paper's vehicle and scenario)");
    if summary.site.is_some() {
        let _ =
            writeln!(out, "(with the landing site, t_f is the powered descent, from ignition to touchdown)");
    }
    let _ = writeln!(
        out,
        "{:<12}{:>7} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "quantity", "unit", "mean", "paper", "std", "paper", "min", "max"
    );
    for ((name, unit, pm, ps), s) in PAPER_TABLE_1.iter().zip(ours) {
        let _ = writeln!(
            out,
            "{name:<12}{unit:>7} {} {pm:>10.4} {} {ps:>10.4} {} {}",
            cell(s, |s| s.mean),
            cell(s, |s| s.std),
            cell(s, |s| s.min),
            cell(s, |s| s.max)
        );
    }
    let _ = writeln!(
        out,
        "\nTable 2: pad velocities at touchdown (m/s; \"paper\": the paper's Table 2, the paper's vehicle)"
    );
    let _ = writeln!(
        out,
        "{:<6} {:>10} {:>10} {:>10} {:>10} | {:>10} {:>10} {:>10} {:>10}",
        "pad", "v_r mean", "paper", "v_r std", "paper", "v_tR mean", "paper", "v_tR std", "paper"
    );
    for (i, (p, (prm, prs, ptm, pts))) in summary.pads.iter().zip(PAPER_TABLE_2).enumerate() {
        let _ = writeln!(
            out,
            "{:<6} {} {prm:>10.4} {} {prs:>10.4} | {} {ptm:>10.4} {} {pts:>10.4}",
            i + 1,
            cell(p.v_r, |s| s.mean),
            cell(p.v_r, |s| s.std),
            cell(p.v_t_rel, |s| s.mean),
            cell(p.v_t_rel, |s| s.std)
        );
    }
    let [lo, hi] = summary.success_ci95;
    let _ = writeln!(
        out,
        "\nsoft touchdowns: {}/{} (95% Wilson interval on P(soft): [{lo:.4}, {hi:.4}])",
        summary.soft_touchdowns, summary.runs
    );
    if let Some(site) = &summary.site {
        site_lines(&mut out, site, summary.touchdown.time_of_flight_s);
    }
    if let Some(p) = summary.touchdown.propellant_kg {
        let _ = writeln!(out, "propellant: {:.1} +/- {:.1} kg", p.mean, p.std);
    }
    if let (Some(d), Some(h)) = (summary.phase_change.duration_s, summary.phase_change.altitude_m) {
        let _ = writeln!(
            out,
            "phase (a): {:.1} +/- {:.1} s, ends at {:.2} +/- {:.2} m",
            d.mean, d.std, h.mean, h.std
        );
    }
    if summary.failed_runs_total > 0 {
        let first = &summary.failed_runs[..summary.failed_runs.len().min(FAILED_RUNS_SHOWN)];
        let listed = first.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
        let more = if summary.failed_runs_total > first.len() { ", ..." } else { "" };
        let _ = writeln!(
            out,
            "failed runs: {} (runs {listed}{more}; every one in runs.csv), by reason {:?}",
            summary.failed_runs_total, summary.failures_by_reason
        );
    }
    let _ = writeln!(out, "wall time {:.3} s, {:.1} runs/s", summary.wall_time_s, summary.runs_per_s);
    out
}

/// The landing site's lines of [`tables`]: the miss, its percentiles, the touchdowns within
/// [`SITE_MISS_BOUND_M`], the hover point's and the believed miss, the coast and the powered
/// descent, and the runs that gave the site up.
fn site_lines(out: &mut String, site: &SiteStats, time_of_flight: Option<Stats>) {
    let km = site.site_downrange_km;
    match site.miss_m {
        Some(m) => {
            let _ = writeln!(
                out,
                "landing site {km} km downrange: miss {:+.3} +/- {:.3} m (min {:+.3}, max {:+.3}; + beyond \
                 the site), {} of {} touchdowns within {SITE_MISS_BOUND_M} m",
                m.mean, m.std, m.min, m.max, site.within_50_m, m.count
            );
        }
        None => {
            let _ = writeln!(out, "landing site {km} km downrange: no touchdown");
        }
    }
    if let Some(p) = site.abs_miss_m {
        let _ = writeln!(
            out,
            "  |miss|: p50 {:.3} m, p95 {:.3} m, p99 {:.3} m, p99.7 {:.3} m, max {:.3} m",
            p.p50, p.p95, p.p99, p.p99_7, p.max
        );
    }
    if let (Some(h), Some(f)) = (site.hover_miss_m, site.fsw_miss_m) {
        let _ = writeln!(
            out,
            "  hover point miss {:+.2} +/- {:.2} m; the flight software's miss at touchdown {:+.3} +/- {:.3} m",
            h.mean, h.std, f.mean, f.std
        );
    }
    if let Some(c) = site.coast_s {
        let mut line = format!("  coast before ignition {:.2} +/- {:.2} s", c.mean, c.std);
        if let Some(p) = site.powered_descent_s {
            line += &format!(", powered descent {:.2} +/- {:.2} s", p.mean, p.std);
        }
        if let Some(t) = time_of_flight {
            line += &format!(", time of flight from periselenium {:.2} +/- {:.2} s", t.mean, t.std);
        }
        let _ = writeln!(out, "{line}");
    }
    let given_up: usize = site.given_up.values().sum();
    if given_up == 0 {
        let _ = writeln!(out, "  no run gave the site up");
    } else {
        let reasons = site.given_up.iter().map(|(k, v)| format!("{k} {v}")).collect::<Vec<_>>().join(", ");
        let runs = if given_up == 1 { "run" } else { "runs" };
        let _ = writeln!(out, "  {given_up} {runs} gave the site up ({reasons}; site_given_up* in runs.csv)");
    }
}

/// Writes `summary.json` into `dir` (created if needed).
pub fn write_summary(dir: &Path, summary: &Summary) -> io::Result<()> {
    fs::create_dir_all(dir).map_err(path_error(dir))?;
    let json = serde_json::to_string_pretty(summary).map_err(io::Error::other)?;
    let path = dir.join("summary.json");
    fs::write(&path, json + "\n").map_err(path_error(&path))
}

/// `runs.csv` written as a campaign streams: the header at creation, then blocks of rows;
/// [`RunsCsv::finish`] flushes and reports the first error. Every error names the file.
pub struct RunsCsv {
    path: PathBuf,
    out: BufWriter<fs::File>,
}

impl RunsCsv {
    /// Creates `dir/runs.csv` (and `dir`) and writes the header.
    pub fn create(dir: &Path) -> io::Result<Self> {
        fs::create_dir_all(dir).map_err(path_error(dir))?;
        let path = dir.join("runs.csv");
        let file = fs::File::create(&path).map_err(path_error(&path))?;
        let mut csv = Self { out: BufWriter::new(file), path };
        write_csv_header(&mut csv.out, RUN_COLUMNS).map_err(path_error(&csv.path))?;
        Ok(csv)
    }

    /// Appends rows.
    pub fn write(&mut self, records: &[RunRecord]) -> io::Result<()> {
        write_csv_rows(&mut self.out, RUN_COLUMNS, records).map_err(path_error(&self.path))
    }

    /// Flushes the buffer and the file to the OS: the error a dropped writer would lose.
    pub fn finish(mut self) -> io::Result<()> {
        self.out.flush().map_err(path_error(&self.path))?;
        self.out.get_ref().sync_all().or_else(ignore_unsupported_sync).map_err(path_error(&self.path))
    }
}

/// Writes `summary.json` and `runs.csv` of a campaign into `dir` (created if needed).
pub fn write_campaign(dir: &Path, campaign: &Campaign) -> io::Result<()> {
    write_summary(dir, &campaign.summary)?;
    let mut csv = RunsCsv::create(dir)?;
    csv.write(&campaign.records)?;
    csv.finish()
}

/// Writes `history_<index>.csv` into `dir`.
pub fn write_history(dir: &Path, index: u64, history: &[HistoryRow]) -> io::Result<PathBuf> {
    fs::create_dir_all(dir).map_err(path_error(dir))?;
    let path = dir.join(format!("history_{index}.csv"));
    let file = fs::File::create(&path).map_err(path_error(&path))?;
    let mut out = BufWriter::new(file);
    write_csv(&mut out, HISTORY_COLUMNS, history).map_err(path_error(&path))?;
    out.flush().map_err(path_error(&path))?;
    Ok(path)
}

/// Writes `fsw_log_<index>.csv` into `dir` ([`crate::flight::fsw_log`]).
pub fn write_fsw_log_file(dir: &Path, index: u64, log: &FswLog) -> io::Result<PathBuf> {
    fs::create_dir_all(dir).map_err(path_error(dir))?;
    let path = dir.join(format!("fsw_log_{index}.csv"));
    let file = fs::File::create(&path).map_err(path_error(&path))?;
    let mut out = BufWriter::new(file);
    write_fsw_log(&mut out, log).map_err(path_error(&path))?;
    out.flush().map_err(path_error(&path))?;
    Ok(path)
}
