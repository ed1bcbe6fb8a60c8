//! `montecarlo`: fly the paper's Monte Carlo campaign (or any other) and print Tables 1 and 2.
//!
//! Exit codes: 0 done, 1 an output file could not be written, 2 bad arguments or configuration
//! (or a `--resume` that does not match the directory's manifest, a damaged directory, a new
//! campaign over an unfinished one without `--force`), 130 interrupted (SIGINT,
//! SIGTERM: the finished runs are written and `summary.json` says `"complete": false`).
//! The campaign streams: the runs file grows block by block as the runs complete, so memory does
//! not grow with `--runs`, and the directory is checkpointed after every block
//! (`lander_sim::campaign_dir`), so `--resume` continues a killed or interrupted campaign. A closed standard output (`montecarlo | head -1`) ends the printing
//! quietly, after the files are written.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use lander_sim::campaign_dir::{DirError, DirOptions, Manifest, Resume, RunsFormat, run_in_dir, verify};
use lander_sim::model::site::inward_km;
use lander_sim::montecarlo::{BLOCK, MAX_THREADS};
use lander_sim::report::{tables, write_fsw_log_file, write_history};
use lander_sim::{CampaignError, CampaignOptions, Config, MAX_RUNS, Scales, fly_run, fly_run_logged};

/// Set by SIGINT / SIGTERM: the campaign stops after committing its finished runs.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Monte Carlo campaign of the lunar descent of Pontani, Celani & Carletta (2022).
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Number of dispersed descents (at most 1,000,000,000).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..=MAX_RUNS))]
    runs: u64,
    /// Campaign seed: run i draws from stream i of this seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores; at most 1024).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=MAX_THREADS))]
    threads: Option<u64>,
    /// TOML configuration; absent fields keep the defaults (or the paper's rules, --paper-rules).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "montecarlo-out")]
    out: PathBuf,
    /// Scale factor on every dispersion (1 = the paper's).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    dispersion_scale: f64,
    /// Scale factor on every error sigma and both engine delays of the error model (1 = as
    /// configured in [navigation], [actuators] and [mass_properties]).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    error_scale: f64,
    /// Re-fly run I of the campaign alone and write its full time history.
    #[arg(long)]
    run_index: Option<u64>,
    /// With --run-index I: re-fly run I of the campaign directory DIR with every parameter its
    /// manifest records (configuration, seed, dispersion and error scales), instead of the
    /// command line's.
    #[arg(
        long,
        value_name = "DIR",
        requires = "run_index",
        conflicts_with_all = ["config", "seed", "dispersion_scale", "error_scale", "paper_rules"]
    )]
    from: Option<PathBuf>,
    /// With --run-index I: also write fsw_log_I.csv, every call of the flight computer in order
    /// with its inputs and outputs (software-in-the-loop replay).
    #[arg(long, requires = "run_index")]
    fsw_log: bool,
    /// No progress bar and no tables on stdout (files are still written).
    #[arg(long)]
    quiet: bool,
    /// Start from the paper's literal rules (this project's four departures off: pad lever, guard
    /// band, terminal jet horizon, anti-windup) instead of this project's defaults; a --config
    /// FILE then changes fields of that.
    #[arg(long)]
    paper_rules: bool,
    /// Write the configuration in use (the defaults or --paper-rules, FILE's fields over them) as
    /// TOML and exit.
    #[arg(long)]
    print_config: bool,
    /// Check the campaign directory DIR without flying anything: its manifest, checkpoint and
    /// summary match their checksums and one another, and its runs file holds every committed
    /// run as committed (length and CRC-32C) and nothing else. Exit 0 when intact, 2 naming the
    /// damaged file and what is wrong.
    #[arg(long, value_name = "DIR")]
    verify: Option<PathBuf>,
    /// Continue the campaign in --out (killed or interrupted), skipping every run already
    /// written; the arguments must match its manifest.json (exit 2 naming what differs).
    #[arg(long)]
    resume: bool,
    /// Without --resume: replace an unfinished or damaged campaign in --out (without it, that
    /// is exit 2; a finished campaign is replaced either way).
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// Runs per checkpoint block of a new campaign directory (and per file of runs.parquet):
    /// what a kill can lose at most. The runs do not depend on it; a resumed campaign keeps the
    /// blocks of its manifest.
    #[arg(long, default_value_t = BLOCK, value_parser = clap::value_parser!(u64).range(1..=MAX_RUNS))]
    block_runs: u64,
    /// The runs file: runs.csv, or runs.parquet (needs a build with `--features parquet`).
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    format: Format,
    /// Also solve each run's true minimum-time phase (a) (model §12) and record
    /// phase_a_optimal_s and optimality_gap (runs.csv, summary.json).
    #[arg(long)]
    optimality: bool,
    /// Print the landing sites (km downrange, model §13) the nominal start reaches and those
    /// that 99.9% of the --runs dispersed starts of --seed reach, from no coast to
    /// [target] coast_limit_s, and exit.
    #[arg(long)]
    site_window: bool,
}

/// `--format`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum Format {
    /// runs.csv.
    Csv,
    /// runs.parquet.
    Parquet,
}

fn usage_error(msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("montecarlo: {msg}");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Some(dir) = &args.verify {
        return verify_dir(dir);
    }
    let base = if args.paper_rules { Config::paper_rules() } else { Config::default() };
    let cfg = match &args.config {
        Some(path) => match Config::from_toml_file_over(&base, path) {
            Ok(cfg) => cfg,
            Err(e) => return usage_error(e),
        },
        None => base,
    };
    if !(args.dispersion_scale.is_finite() && args.dispersion_scale >= 0.0) {
        return usage_error(format!(
            "invalid value '{}' for '--dispersion-scale': must be finite and >= 0",
            args.dispersion_scale
        ));
    }
    if !(args.error_scale.is_finite() && args.error_scale >= 0.0) {
        return usage_error(format!(
            "invalid value '{}' for '--error-scale': must be finite and >= 0",
            args.error_scale
        ));
    }
    if let Err(e) = cfg.validate_scaled(args.error_scale) {
        return usage_error(format!("--error-scale {}: {e}", args.error_scale));
    }
    if args.print_config {
        return print_report(cfg.to_toml_string());
    }
    if args.site_window {
        let scales = Scales { dispersion: args.dispersion_scale, error: args.error_scale };
        let Some(w) = lander_sim::campaign::site_window::site_window(&cfg, args.seed, args.runs, scales)
        else {
            return usage_error("--site-window: the nominal start's reach could not be solved");
        };
        let (lo, hi) = inward_km(w.nominal.0, w.nominal.1);
        let mut text = format!(
            "Landing sites reached, km of surface downrange of the start's ground point at t = 0 \
             (no coast to target.coast_limit_s = {} s; rounded inward to the metre):\n  nominal start: \
             {lo:.3} .. {hi:.3}\n",
            cfg.target.coast_limit_s
        );
        match w.dispersed.map(|(a, b)| inward_km(a, b)) {
            Some((a, b)) => {
                text += &format!(
                    "  99.9% of {} dispersed starts (seed {}): {a:.3} .. {b:.3}\n",
                    w.starts, args.seed
                )
            }
            None => text += &format!("  99.9% of {} dispersed starts (seed {}): none\n", w.starts, args.seed),
        }
        if w.unsolved > 0 {
            text += &format!("  ({} starts whose reach could not be solved)\n", w.unsolved);
        }
        return print_report(text);
    }
    if let Some(index) = args.run_index {
        let Some(dir) = &args.from else {
            let scales = Scales { dispersion: args.dispersion_scale, error: args.error_scale };
            return single_run(&args, &cfg, args.seed, scales, index);
        };
        let manifest = match Manifest::read(dir) {
            Ok(m) => m,
            Err(e) => return usage_error(format!("--from {}: {e}", dir.display())),
        };
        let stored = match manifest.configuration() {
            Ok(c) => c,
            Err(e) => return usage_error(format!("--from {}: manifest.json: {e}", dir.display())),
        };
        if index >= manifest.runs {
            return usage_error(format!(
                "--run-index {index}: the campaign in {} has runs 0..{}",
                dir.display(),
                manifest.runs
            ));
        }
        let scales = Scales { dispersion: manifest.dispersion_scale, error: manifest.error_scale };
        return single_run(&args, &stored, manifest.seed, scales, index);
    }

    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let bar = if show_progress {
        let bar = ProgressBar::with_draw_target(Some(args.runs), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}")
                .expect("a valid progress template"),
        );
        bar.enable_steady_tick(Duration::from_millis(200));
        bar
    } else {
        ProgressBar::hidden()
    };
    let progress = |done: usize| bar.set_position(done as u64);
    let opts = CampaignOptions {
        dispersion_scale: args.dispersion_scale,
        error_scale: args.error_scale,
        threads: args.threads.map(|k| k as usize),
        progress: Some(&progress),
        cancel: Some(&INTERRUPTED),
        optimality: args.optimality,
    };
    let format = match args.format {
        Format::Csv => RunsFormat::Csv,
        Format::Parquet => RunsFormat::Parquet,
    };
    if let Err(e) = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed)) {
        eprintln!(
            "montecarlo: cannot handle SIGINT/SIGTERM ({e}); an interruption loses the block in flight"
        );
    }
    let resume = if args.resume { Resume::Yes } else { Resume::No };
    let dir_opts = DirOptions { format, resume, block_runs: args.block_runs, replace: args.force };
    let summary = match run_in_dir(&cfg, args.seed, args.runs, &opts, &args.out, &dir_opts) {
        Ok(s) => s,
        Err(DirError::Campaign(CampaignError::Config(e))) => return usage_error(e),
        Err(DirError::Campaign(CampaignError::Output(e)) | DirError::Io(e)) => return output_error(e),
        Err(
            e @ (DirError::Mismatch { .. }
            | DirError::NothingToResume(_)
            | DirError::Occupied { .. }
            | DirError::NotADirectory(_)
            | DirError::FormatUnavailable
            | DirError::Damaged(_)
            | DirError::Locked(_)),
        ) => {
            return usage_error(e);
        }
        Err(e @ DirError::Interrupted { .. }) => {
            bar.finish_and_clear();
            eprintln!(
                "montecarlo: {e}; wrote the finished runs and {}/summary.json (\"complete\": false); \
                 continue with --resume",
                args.out.display()
            );
            return ExitCode::from(130);
        }
        Err(e) => {
            eprintln!("montecarlo: {e}");
            return ExitCode::FAILURE;
        }
    };
    bar.finish_and_clear();
    if args.quiet {
        return ExitCode::SUCCESS;
    }
    let out = args.out.display();
    print_report(format!(
        "{} runs, seed {}, dispersion scale {}, error scale {}\n{}wrote {out}/summary.json and {out}/{}\n",
        summary.runs,
        args.seed,
        args.dispersion_scale,
        args.error_scale,
        tables(&summary),
        format.file_name()
    ))
}

/// `--verify DIR`: what the directory commits, or the damage (exit 2).
fn verify_dir(dir: &std::path::Path) -> ExitCode {
    match verify(dir) {
        Ok(v) => {
            let m = &v.manifest;
            let state = if v.complete() {
                "complete".to_string()
            } else {
                "incomplete (resume with --resume)".into()
            };
            let busy = if v.busy { " so far" } else { "" };
            println!(
                "{}: intact{busy}; {} of {} runs committed (seed {}, {}), {state}",
                dir.display(),
                v.committed_runs,
                m.runs,
                m.seed,
                m.format.file_name()
            );
            if v.busy {
                println!(
                    "being written by a campaign now (its lock {} is held): what it commits next is \
                     not checked",
                    dir.join(".lock").display()
                );
            } else if v.summary.is_none() {
                println!("no summary.json yet (--resume writes it)");
            }
            if v.uncommitted_bytes > 0 {
                println!(
                    "{} bytes past the committed runs: the block in flight when the campaign stopped \
                     (--resume drops them)",
                    v.uncommitted_bytes
                );
            }
            if !v.uncommitted_parts.is_empty() {
                println!(
                    "parts written past the committed runs: {} (the block in flight; --resume drops them)",
                    v.uncommitted_parts.join(", ")
                );
            }
            ExitCode::SUCCESS
        }
        Err(DirError::Io(e)) => {
            eprintln!("montecarlo: cannot read {e}");
            ExitCode::FAILURE
        }
        Err(e) => usage_error(e),
    }
}

fn output_error(e: std::io::Error) -> ExitCode {
    eprintln!("montecarlo: cannot write {e}");
    ExitCode::FAILURE
}

/// Prints the report on stdout. A closed pipe (the reader has gone, as with `| head -1`) is not
/// an error: the files are written and there is nobody left to tell.
fn print_report(text: String) -> ExitCode {
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("montecarlo: cannot write to standard output: {e}");
            ExitCode::FAILURE
        }
    }
}

fn single_run(args: &Args, cfg: &Config, seed: u64, scales: Scales, index: u64) -> ExitCode {
    let flown = if args.fsw_log {
        fly_run_logged(cfg, seed, index, scales).map(|(f, log)| (f, Some(log)))
    } else {
        fly_run(cfg, seed, index, scales, true).map(|f| (f, None))
    };
    let (mut flight, fsw_log) = match flown {
        Ok(f) => f,
        Err(e) => return usage_error(e),
    };
    if args.optimality {
        lander_sim::optimality::annotate(cfg, &mut flight.record);
    }
    let history = flight.history.as_deref().unwrap_or_default();
    let path = match write_history(&args.out, index, history) {
        Ok(p) => p,
        Err(e) => return output_error(e),
    };
    let log_path = match fsw_log.map(|log| write_fsw_log_file(&args.out, index, &log).map(|p| (p, log))) {
        Some(Ok((p, log))) => Some((p, log.calls.len())),
        Some(Err(e)) => return output_error(e),
        None => None,
    };
    if args.quiet {
        return ExitCode::SUCCESS;
    }
    let r = &flight.record;
    let mut text = format!(
        "run {index} of seed {seed} (dispersion scale {}, error scale {}): {}\n",
        scales.dispersion,
        scales.error,
        if r.success { "soft touchdown" } else { "FAILED" }
    );
    if let Some(f) = &r.failure {
        text += &format!("  {f}\n");
    }
    if let Some(pc) = r.phase_change {
        text += &format!(
            "  phase change at t = {:.2} s, altitude {:.2} m, v_r {:.3} m/s, v_t,R {:.3} m/s, tilt {:.1} deg\n",
            pc.time, pc.altitude, pc.v_r, pc.v_t_rel, pc.tilt_deg
        );
    }
    if let Some(td) = r.touchdown {
        text += &format!(
            "  touchdown at t = {:.2} s: v_r {:.4} m/s, v_t,R {:.4} m/s, tilt {:.3} deg, rate {:.3} deg/s, propellant {:.1} kg\n",
            td.time_of_flight_s, td.v_r, td.v_t_rel, td.tilt_deg, td.rate_deg_s, td.propellant_kg
        );
    }
    if let Some(km) = r.site_downrange_km {
        text += &site_line(r, km);
    }
    if let (Some(t), Some(g)) = (r.phase_a_optimal_s, r.optimality_gap) {
        text += &format!("  phase (a) minimum time {t:.3} s, optimality gap {:.3}%\n", 100.0 * g);
    }
    if r.guidance_fallbacks > 0 {
        text += &format!("  {} phase (a) samples fell back to the flat law\n", r.guidance_fallbacks);
    }
    text += &format!("wrote {} ({} rows)\n", path.display(), history.len());
    if let Some((p, calls)) = log_path {
        text += &format!("wrote {} ({calls} flight-computer calls)\n", p.display());
    }
    print_report(text)
}

/// The landing site's lines of the one-run summary: the miss, the coast and the powered descent,
/// and when and why the site was given up.
fn site_line(r: &lander_sim::RunRecord, km: f64) -> String {
    let mut text = format!("  site {km} km downrange: ");
    match (r.miss_m, r.touchdown) {
        (Some(m), Some(td)) => {
            text += &format!("miss {m:+.3} m (+ beyond the site)");
            if let Some(h) = r.hover_miss_m {
                text += &format!(", hover point {h:+.2} m");
            }
            if let Some(f) = r.fsw_miss_m {
                text += &format!(", the flight software's miss {f:+.3} m");
            }
            let coast = r.coast_s.unwrap_or(0.0);
            text += &format!("; coast {coast:.2} s, powered descent {:.2} s", td.time_of_flight_s - coast);
        }
        _ => text += "no touchdown",
    }
    text += "\n";
    if let Some(reason) = &r.site_given_up {
        text += &format!("  site given up: {reason}");
        if let Some(t) = r.site_given_up_s {
            text += &format!(" at t = {t:.2} s");
        }
        if let Some(m) = r.site_given_up_m {
            let (what, unit) = match reason.as_str() {
                "arc_dives" => ("the arc's predicted lowest altitude relative to the hover point", "m"),
                "finish_turns" => ("the free-range finish's predicted turn of the thrust", "deg"),
                "out_of_range" => ("the site fix at phase (b)'s first sample, beyond the site", "m"),
                _ => ("the site beyond the predicted reach", "m"),
            };
            text += &format!(" ({what}: {m:+.1} {unit})");
        }
        text += "\n";
    }
    text
}
