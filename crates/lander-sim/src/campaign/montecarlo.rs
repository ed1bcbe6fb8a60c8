//! Monte Carlo campaigns (paper Sect. 6, model §7).
//!
//! Run i of a campaign with seed S draws its dispersions from ChaCha8 stream i of the generator
//! seeded with S: every run has its own independent stream, so a run can be re-flown alone and a
//! campaign gives the same numbers on any number of threads and in any chunking. The simulator's
//! transcendental functions, and the Gaussian draws of the dispersions ([`crate::model::sampling`]),
//! come from the pure-Rust `libm` (not the platform's C library), so the numbers do not depend on
//! the machine's libc either.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::campaign::stats::{Summary, SummaryAccumulator};
use crate::config::Config;
use crate::error::{ConfigError, FailureReason};
use crate::flight::computer::{flight_computer, flight_computer_params, site_target};
use crate::flight::descent::fly_validated;
use crate::flight::fsw_log::FswLog;
use crate::flight::record::{Flight, RunRecord};
use crate::model::draws::{RunDraws, Scales};
use gnc_core::FlightComputer;

/// The most runs one campaign may have (`runs`, and the end of a run range): about ten days
/// on two cores. Larger counts are refused with [`ConfigError::Argument`] naming `runs`.
pub const MAX_RUNS: u64 = 1_000_000_000;

/// The most worker threads a campaign may ask for: more than any machine has cores.
pub const MAX_THREADS: u64 = 1024;

/// The most runs whose records one call may hold in memory ([`run_campaign`], [`run_range`]):
/// about 3.5 GB of records. The CLI streams its campaign and is bounded by [`MAX_RUNS`] only.
pub const MAX_IN_MEMORY_RUNS: u64 = 10_000_000;

/// How to run a campaign besides (config, seed, runs).
pub struct CampaignOptions<'a> {
    /// Dispersion scale factor (1 = the paper's).
    pub dispersion_scale: f64,
    /// Error-model scale factor: multiplies every error sigma and both engine delays (1 = as
    /// configured; model §11).
    pub error_scale: f64,
    /// Worker threads; `None` uses rayon's global pool (all cores).
    pub threads: Option<usize>,
    /// Called from worker threads with the number of runs done so far.
    pub progress: Option<&'a (dyn Fn(usize) + Sync)>,
    /// Set to stop the campaign early (runs not started are skipped; the campaign returns
    /// [`CampaignError::Cancelled`]).
    pub cancel: Option<&'a AtomicBool>,
    /// Also solve each run's minimum-time phase (a) and record its optimality gap
    /// ([`crate::flight::optimality`]; off: nothing is computed).
    pub optimality: bool,
}

impl Default for CampaignOptions<'_> {
    fn default() -> Self {
        Self {
            dispersion_scale: 1.0,
            error_scale: 1.0,
            threads: None,
            progress: None,
            cancel: None,
            optimality: false,
        }
    }
}

impl CampaignOptions<'_> {
    /// The dispersion and error scales.
    pub fn scales(&self) -> Scales {
        Scales { dispersion: self.dispersion_scale, error: self.error_scale }
    }
}

/// A campaign that could not run or did not finish.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// Bad configuration or argument.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Stopped through `CampaignOptions::cancel`.
    #[error("campaign cancelled after {done} runs")]
    Cancelled {
        /// Runs completed before the stop.
        done: usize,
    },
    /// The thread pool could not be built.
    #[error("cannot start {threads} worker threads: {message}")]
    ThreadPool {
        /// Requested threads.
        threads: usize,
        /// The system's message.
        message: String,
    },
    /// The sink of a streaming campaign could not take a block of records (an output error).
    #[error("{0}")]
    Output(#[source] std::io::Error),
}

/// A finished campaign: one record per run in index order, and its statistics.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Per-run records, ordered by run index.
    pub records: Vec<RunRecord>,
    /// Statistics (the summary.json content).
    pub summary: Summary,
}

/// Runs flown per block of a campaign: the records of one block are held in memory at a time,
/// in index order, before they go to the caller (and a campaign directory is checkpointed after
/// each block: [`crate::output::campaign_dir`]). 8192 runs are about 5 s on two cores: few enough that an
/// interruption loses little, enough that the per-block barrier and fsync cost well under 1%.
pub const BLOCK: u64 = 8192;

/// Checks the scales (finite, >= 0) and the configuration under its error scale.
fn check_scales(cfg: &Config, scales: Scales) -> Result<(), ConfigError> {
    if !(scales.dispersion.is_finite() && scales.dispersion >= 0.0) {
        return Err(ConfigError::Argument {
            name: "dispersion_scale",
            value: scales.dispersion.to_string(),
            bound: "must be finite and >= 0".into(),
        });
    }
    cfg.validate_scaled(scales.error)
}

fn check_runs(name: &'static str, runs: u64, max: u64, held: &str) -> Result<(), ConfigError> {
    if (1..=max).contains(&runs) {
        Ok(())
    } else {
        Err(ConfigError::Argument {
            name,
            value: runs.to_string(),
            bound: format!("must be in [1, {max}]{held}").into(),
        })
    }
}

/// Re-flies run `index` of campaign `seed` alone (with its history when asked): the same record
/// as row `index` of the campaign, including a recorded failure for an invalid dispersed start.
/// `scale` is the dispersion scale, or both scales ([`Scales`]).
pub fn fly_run(
    cfg: &Config,
    seed: u64,
    index: u64,
    scale: impl Into<Scales>,
    record_history: bool,
) -> Result<Flight, ConfigError> {
    let scale = scale.into();
    check_scales(cfg, scale)?;
    let fsw = flight_computer(cfg)?;
    Ok(fly_validated(cfg, index, &RunDraws::draw(cfg, seed, index, scale), record_history, fsw, None))
}

/// Flies run `index` of campaign `seed` from the given start `initial` (no dispersion drawn):
/// the run's error draws and noise stream under `scales.error`.
pub fn fly_from(
    cfg: &Config,
    seed: u64,
    index: u64,
    scales: impl Into<Scales>,
    initial: crate::model::initial::InitialState,
    record_history: bool,
) -> Result<Flight, ConfigError> {
    let scales = scales.into();
    check_scales(cfg, scales)?;
    initial.validate(cfg)?;
    let fsw = flight_computer(cfg)?;
    let draws = RunDraws::with_initial(cfg, seed, index, scales, initial);
    Ok(fly_validated(cfg, index, &draws, record_history, fsw, None))
}

/// [`fly_run`] with its history and the log of every call of its flight computer
/// ([`crate::flight::fsw_log`]), for software-in-the-loop replay. The log's source line names the run,
/// the seed, the dispersion scale and the configuration (`Config::default()`,
/// `Config::paper_rules()`, or a custom one).
pub fn fly_run_logged(
    cfg: &Config,
    seed: u64,
    index: u64,
    scale: impl Into<Scales>,
) -> Result<(Flight, FswLog), ConfigError> {
    let scale = scale.into();
    check_scales(cfg, scale)?;
    let fsw = flight_computer(cfg)?;
    let which = if *cfg == Config::default() {
        "Config::default()"
    } else if *cfg == Config::paper_rules() {
        "Config::paper_rules()"
    } else {
        "a custom configuration"
    };
    let errors = if scale.error == 1.0 { String::new() } else { format!(", error scale {}", scale.error) };
    let source = format!(
        "run {index} of campaign seed {seed}, dispersion scale {}{errors}, {which}",
        scale.dispersion
    );
    let mut log = FswLog::new(source, flight_computer_params(cfg), site_target(cfg));
    let draws = RunDraws::draw(cfg, seed, index, scale);
    let flight = fly_validated(cfg, index, &draws, true, fsw, Some(&mut log));
    Ok((flight, log))
}

/// How one run of a campaign is flown: (config, index, draws, flight computer) -> record.
pub(crate) type FlyFn = dyn Fn(&Config, u64, &RunDraws, FlightComputer) -> RunRecord + Sync;

pub(crate) fn fly_record(cfg: &Config, index: u64, draws: &RunDraws, fsw: FlightComputer) -> RunRecord {
    fly_validated(cfg, index, draws, false, fsw, None).record
}

/// Flies one run with a panic caught at the run boundary: a panic becomes the run's recorded
/// failure ([`FailureReason::Panic`] with its message) and the campaign goes on.
pub(crate) fn fly_isolated(
    cfg: &Config,
    index: u64,
    draws: &RunDraws,
    fsw: &FlightComputer,
    fly: &FlyFn,
) -> RunRecord {
    let flown = catch_unwind(AssertUnwindSafe(|| fly(cfg, index, draws, fsw.clone())));
    flown.unwrap_or_else(|payload| {
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic with a non-text payload".to_string());
        RunRecord::not_flown(cfg, index, draws, FailureReason::Panic(message), fsw)
    })
}

/// What every block of one campaign shares.
struct Blocks<'a> {
    cfg: &'a Config,
    seed: u64,
    opts: &'a CampaignOptions<'a>,
    fsw: FlightComputer,
    done: AtomicUsize,
    fly: &'a FlyFn,
    block: u64,
}

impl Blocks<'_> {
    fn cancelled(&self) -> bool {
        self.opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Flies runs `start..end` in parallel; their records in index order, and whether the
    /// block is whole (false when cancelled: the records are then the finished prefix).
    fn fly(&self, start: u64, end: u64) -> (Vec<RunRecord>, bool) {
        let results: Vec<Option<RunRecord>> = (start..end)
            .into_par_iter()
            .map(|i| {
                if self.cancelled() {
                    return None;
                }
                let draws = RunDraws::draw(self.cfg, self.seed, i, self.opts.scales());
                let mut record = fly_isolated(self.cfg, i, &draws, &self.fsw, self.fly);
                if self.opts.optimality {
                    crate::flight::optimality::annotate(self.cfg, &mut record);
                }
                let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(p) = self.opts.progress {
                    p(n);
                }
                Some(record)
            })
            .collect();
        let whole = results.iter().all(Option::is_some);
        (results.into_iter().map_while(|r| r).collect(), whole)
    }

    /// Flies `start..end` block by block, handing each block's records to `sink` in index order.
    /// When cancelled, the finished prefix of the block in flight still goes to `sink`.
    fn stream(
        &self,
        start: u64,
        end: u64,
        sink: &mut dyn FnMut(&[RunRecord]) -> std::io::Result<()>,
    ) -> Result<(), CampaignError> {
        let mut block_start = start;
        while block_start < end {
            let block_end = end.min(block_start.saturating_add(self.block));
            let (records, whole) = self.fly(block_start, block_end);
            if !records.is_empty() {
                sink(&records).map_err(CampaignError::Output)?;
            }
            if !whole || self.cancelled() {
                let done = block_start - start + records.len() as u64;
                return Err(CampaignError::Cancelled { done: done as usize });
            }
            block_start = block_end;
        }
        Ok(())
    }
}

/// Runs `work` on `threads` worker threads (rayon's global pool when `None`).
pub(crate) fn in_pool<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> Result<T, CampaignError> + Send,
) -> Result<T, CampaignError> {
    match threads {
        None => work(),
        Some(0) => {
            Err(ConfigError::Argument { name: "threads", value: "0".into(), bound: "must be >= 1".into() }
                .into())
        }
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .map_err(|e| CampaignError::ThreadPool { threads: k, message: e.to_string() })?
            .install(work),
    }
}

/// Flies runs `start..end` of campaign `seed` and streams their records to `sink`, block by
/// block in index order; `fly` flies one run.
#[allow(clippy::too_many_arguments)]
fn stream_range(
    cfg: &Config,
    seed: u64,
    start: u64,
    end: u64,
    opts: &CampaignOptions<'_>,
    fly: &FlyFn,
    block: u64,
    sink: &mut (dyn FnMut(&[RunRecord]) -> std::io::Result<()> + Send),
) -> Result<(), CampaignError> {
    check_scales(cfg, opts.scales())?;
    let fsw = flight_computer(cfg).map_err(ConfigError::from)?;
    let block = block.max(1);
    let blocks = Blocks { cfg, seed, opts, fsw, done: AtomicUsize::new(0), fly, block };
    in_pool(opts.threads, || blocks.stream(start, end, sink))
}

/// Flies runs `start..end` of campaign `seed` in parallel and returns their records in index
/// order. This is the unit a distributed campaign splits into chunks: at most
/// [`MAX_IN_MEMORY_RUNS`] runs, ending at most at [`MAX_RUNS`].
pub fn run_range(
    cfg: &Config,
    seed: u64,
    start: u64,
    end: u64,
    opts: &CampaignOptions<'_>,
) -> Result<Vec<RunRecord>, CampaignError> {
    if end < start {
        return Err(ConfigError::Argument {
            name: "end",
            value: end.to_string(),
            bound: "must be >= start".into(),
        }
        .into());
    }
    if end > MAX_RUNS {
        return Err(ConfigError::Argument {
            name: "end",
            value: end.to_string(),
            bound: format!("must be <= {MAX_RUNS}").into(),
        }
        .into());
    }
    if end - start > MAX_IN_MEMORY_RUNS {
        return Err(ConfigError::Argument {
            name: "end - start",
            value: (end - start).to_string(),
            bound: format!("must be <= {MAX_IN_MEMORY_RUNS} (records held in memory)").into(),
        }
        .into());
    }
    let mut records = Vec::new();
    stream_range(cfg, seed, start, end, opts, &fly_record, BLOCK, &mut |block| {
        records.extend_from_slice(block);
        Ok(())
    })?;
    Ok(records)
}

/// Runs the campaign (config, seed, runs) in memory (at most [`MAX_IN_MEMORY_RUNS`] runs) and
/// computes its statistics. [`stream_campaign`] runs any size up to [`MAX_RUNS`].
pub fn run_campaign(
    cfg: &Config,
    seed: u64,
    runs: u64,
    opts: &CampaignOptions<'_>,
) -> Result<Campaign, CampaignError> {
    check_runs("runs", runs, MAX_IN_MEMORY_RUNS, " for a campaign held in memory")?;
    let mut records = Vec::new();
    let summary = stream_campaign(cfg, seed, runs, opts, &mut |block| {
        records.extend_from_slice(block);
        Ok(())
    })?;
    Ok(Campaign { records, summary })
}

/// Runs the campaign (config, seed, runs), handing the records to `sink` block by block in index
/// order as they complete, and returns its statistics from streaming accumulators: memory does
/// not grow with the run count (but for the list of failed runs). `runs` is at most
/// [`MAX_RUNS`]. A sink error ends the campaign with [`CampaignError::Output`].
pub fn stream_campaign(
    cfg: &Config,
    seed: u64,
    runs: u64,
    opts: &CampaignOptions<'_>,
    sink: &mut (dyn FnMut(&[RunRecord]) -> std::io::Result<()> + Send),
) -> Result<Summary, CampaignError> {
    check_runs("runs", runs, MAX_RUNS, "")?;
    stream_with(cfg, seed, runs, opts, &fly_record, sink)
}

/// Flies runs `start..end` of campaign `seed`, handing their records to `sink` in blocks of
/// `block` runs in index order (the unit of a resumable campaign, [`crate::output::campaign_dir`]).
/// When `opts.cancel` is set, the finished prefix of the block in flight goes to `sink` and the
/// result is [`CampaignError::Cancelled`] with the runs handed over. `end` is at most
/// [`MAX_RUNS`]; the records do not depend on `block`.
pub fn stream_runs(
    cfg: &Config,
    seed: u64,
    start: u64,
    end: u64,
    block: u64,
    opts: &CampaignOptions<'_>,
    sink: &mut (dyn FnMut(&[RunRecord]) -> std::io::Result<()> + Send),
) -> Result<(), CampaignError> {
    if end < start || end > MAX_RUNS {
        return Err(ConfigError::Argument {
            name: "end",
            value: end.to_string(),
            bound: "must be in [start, 1000000000]".into(),
        }
        .into());
    }
    stream_range(cfg, seed, start, end, opts, &fly_record, block, sink)
}

fn stream_with(
    cfg: &Config,
    seed: u64,
    runs: u64,
    opts: &CampaignOptions<'_>,
    fly: &FlyFn,
    sink: &mut (dyn FnMut(&[RunRecord]) -> std::io::Result<()> + Send),
) -> Result<Summary, CampaignError> {
    let started = Instant::now();
    let mut acc = SummaryAccumulator::default();
    stream_range(cfg, seed, 0, runs, opts, fly, BLOCK, &mut |block| {
        block.iter().for_each(|r| acc.push(r));
        sink(block)
    })?;
    let mut summary = acc.finish(seed, opts.dispersion_scale, started.elapsed().as_secs_f64());
    summary.error_scale = opts.error_scale;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::draws::dispersed_initial;

    #[test]
    fn a_panic_in_one_run_is_recorded_and_the_campaign_goes_on() {
        let cfg = Config::default();
        let opts = CampaignOptions { threads: Some(2), ..Default::default() };
        let faulty = |cfg: &Config, index: u64, draws: &RunDraws, fsw: FlightComputer| {
            if index == 2 {
                panic!("injected fault in run {index}");
            }
            fly_record(cfg, index, draws, fsw)
        };
        let mut records = Vec::new();
        let summary = stream_with(&cfg, 1, 4, &opts, &faulty, &mut |b| {
            records.extend_from_slice(b);
            Ok(())
        })
        .unwrap();
        assert_eq!(records.iter().map(|r| r.index).collect::<Vec<_>>(), [0, 1, 2, 3]);
        assert_eq!(records[2].failure, Some(FailureReason::Panic("injected fault in run 2".into())));
        assert_eq!(records[2].initial, dispersed_initial(&cfg, 1, 2, 1.0));
        let clean = run_range(&cfg, 1, 0, 4, &opts).unwrap();
        for i in [0, 1, 3] {
            assert_eq!(records[i], clean[i], "run {i} must not be touched by run 2's panic");
        }
        assert_eq!((summary.runs, summary.soft_touchdowns, summary.failed_runs.clone()), (4, 3, vec![2]));
        assert_eq!(summary.failures_by_reason.get("panic"), Some(&1));
    }

    #[test]
    fn a_sink_error_ends_the_campaign_with_it() {
        let cfg = Config::default();
        let e = stream_campaign(&cfg, 1, 2, &CampaignOptions::default(), &mut |_| {
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(matches!(e, CampaignError::Output(_)) && e.to_string() == "disk full", "{e}");
    }

    #[test]
    fn run_counts_are_bounded() {
        let cfg = Config::default();
        let o = CampaignOptions::default();
        for runs in [0, MAX_IN_MEMORY_RUNS + 1, u64::MAX] {
            let e = run_campaign(&cfg, 1, runs, &o).unwrap_err().to_string();
            assert!(e.contains("`runs`") && e.contains("[1, 10000000]"), "{e}");
        }
        for runs in [0, MAX_RUNS + 1, u64::MAX] {
            let e = stream_campaign(&cfg, 1, runs, &o, &mut |_| Ok(())).unwrap_err().to_string();
            assert!(e.contains("`runs`") && e.contains("[1, 1000000000]"), "{e}");
        }
        let e = run_range(&cfg, 1, 0, MAX_IN_MEMORY_RUNS + 1, &o).unwrap_err().to_string();
        assert!(e.contains("`end - start`"), "{e}");
        let e = run_range(&cfg, 1, MAX_RUNS, u64::MAX, &o).unwrap_err().to_string();
        assert!(e.contains("`end`"), "{e}");
        assert_eq!(MAX_RUNS.to_string(), "1000000000");
        assert_eq!(MAX_IN_MEMORY_RUNS.to_string(), "10000000");
    }
}
