//! Monte Carlo campaigns (paper Sect. 6, SPEC 7).
//!
//! Run i of a campaign with seed S draws its dispersions from ChaCha8 stream i of the generator
//! seeded with S: every run has its own independent stream, so a run can be re-flown alone and a
//! campaign gives the same numbers on any number of threads and in any chunking. The simulator's
//! transcendental functions, and the Gaussian draws of the dispersions ([`crate::sampling`]),
//! come from the pure-Rust `libm` (not the platform's C library), so the numbers do not depend on
//! the machine's libc either.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::config::Config;
use crate::error::ConfigError;
use crate::flight::flight_computer;
use crate::sampling::standard_normal_pair;
use crate::sim::{Flight, InitialState, RunRecord, fly_validated};
use crate::stats::Summary;

/// The most runs one campaign may have (`runs`, and the end of a run range): about ten days
/// on two cores. Larger counts are refused with [`ConfigError::Argument`] naming `runs`.
pub const MAX_RUNS: u64 = 1_000_000_000;

/// The most runs whose records one call may hold in memory ([`run_campaign`], [`run_range`]):
/// about 3.5 GB of records. The CLI streams its campaign and is bounded by [`MAX_RUNS`] only.
pub const MAX_IN_MEMORY_RUNS: u64 = 10_000_000;

/// The dispersed start of run `index` of the campaign `seed`, dispersions scaled by `scale`.
///
/// Draws, in this order, from the run's own stream: a Gaussian pair (r0, the velocity-error
/// magnitude), a Gaussian pair (psi0, psi0'), then the velocity-error direction (uniform in
/// [0, 2 pi), from r_hat towards t_hat). The Gaussian pairs are Box–Muller draws
/// ([`standard_normal_pair`]), the same bits on every machine.
pub fn dispersed_initial(cfg: &Config, seed: u64, index: u64, scale: f64) -> InitialState {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let d = &cfg.dispersions;
    let (zr, zv) = standard_normal_pair(&mut rng);
    let (zpsi, zrate) = standard_normal_pair(&mut rng);
    let dr = zr * d.r0_sigma * scale;
    let dv = zv * d.v0_sigma * scale;
    let dpsi = zpsi * d.psi0_sigma_deg.to_radians() * scale;
    let drate = zrate * d.rate0_sigma_deg_s.to_radians() * scale;
    let direction = rng.random::<f64>() * std::f64::consts::TAU;
    let nominal = InitialState::nominal(cfg);
    InitialState {
        r: nominal.r + dr,
        xi: nominal.xi,
        v_r: nominal.v_r + dv * libm::cos(direction),
        v_t: nominal.v_t + dv * libm::sin(direction),
        psi: nominal.psi + dpsi,
        rate: nominal.rate + drate,
    }
}

/// How to run a campaign besides (config, seed, runs).
pub struct CampaignOptions<'a> {
    /// Dispersion scale factor (1 = the paper's).
    pub dispersion_scale: f64,
    /// Worker threads; `None` uses rayon's global pool (all cores).
    pub threads: Option<usize>,
    /// Called from worker threads with the number of runs done so far.
    pub progress: Option<&'a (dyn Fn(usize) + Sync)>,
    /// Set to stop the campaign early (runs not started are skipped; the campaign returns
    /// [`CampaignError::Cancelled`]).
    pub cancel: Option<&'a AtomicBool>,
}

impl Default for CampaignOptions<'_> {
    fn default() -> Self {
        Self { dispersion_scale: 1.0, threads: None, progress: None, cancel: None }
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
}

/// A finished campaign: one record per run in index order, and its statistics.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Per-run records, ordered by run index.
    pub records: Vec<RunRecord>,
    /// Statistics (the summary.json content).
    pub summary: Summary,
}

fn check_scale(scale: f64) -> Result<(), ConfigError> {
    if scale.is_finite() && scale >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Argument {
            name: "dispersion_scale",
            value: scale.to_string(),
            bound: "must be finite and >= 0",
        })
    }
}

/// Re-flies run `index` of campaign `seed` alone (with its history when asked): the same record
/// as row `index` of the campaign, including a recorded failure for an invalid dispersed start.
pub fn fly_run(
    cfg: &Config,
    seed: u64,
    index: u64,
    scale: f64,
    record_history: bool,
) -> Result<Flight, ConfigError> {
    cfg.validate()?;
    check_scale(scale)?;
    let fsw = flight_computer(cfg)?;
    Ok(fly_validated(cfg, index, dispersed_initial(cfg, seed, index, scale), record_history, fsw))
}

/// Flies runs `start..end` of campaign `seed` in parallel and returns their records in index
/// order. This is the unit a distributed campaign splits into chunks.
pub fn run_range(
    cfg: &Config,
    seed: u64,
    start: u64,
    end: u64,
    opts: &CampaignOptions<'_>,
) -> Result<Vec<RunRecord>, CampaignError> {
    cfg.validate()?;
    check_scale(opts.dispersion_scale)?;
    if end < start {
        return Err(
            ConfigError::Argument { name: "end", value: end.to_string(), bound: "must be >= start" }.into()
        );
    }
    let fsw = flight_computer(cfg).map_err(ConfigError::from)?;
    let done = AtomicUsize::new(0);
    let cancelled = || opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let work = || -> Vec<Option<RunRecord>> {
        (start..end)
            .into_par_iter()
            .map(|i| {
                if cancelled() {
                    return None;
                }
                let initial = dispersed_initial(cfg, seed, i, opts.dispersion_scale);
                let record = fly_validated(cfg, i, initial, false, fsw.clone()).record;
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(p) = opts.progress {
                    p(n);
                }
                Some(record)
            })
            .collect()
    };
    let results = match opts.threads {
        None => work(),
        Some(k) => rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .map_err(|e| CampaignError::ThreadPool { threads: k, message: e.to_string() })?
            .install(work),
    };
    if cancelled() || results.iter().any(Option::is_none) {
        return Err(CampaignError::Cancelled { done: done.load(Ordering::Relaxed) });
    }
    Ok(results.into_iter().flatten().collect())
}

/// Runs the campaign (config, seed, runs) and computes its statistics.
pub fn run_campaign(
    cfg: &Config,
    seed: u64,
    runs: u64,
    opts: &CampaignOptions<'_>,
) -> Result<Campaign, CampaignError> {
    if runs == 0 {
        return Err(ConfigError::Argument { name: "runs", value: "0".into(), bound: "must be >= 1" }.into());
    }
    if opts.threads == Some(0) {
        return Err(
            ConfigError::Argument { name: "threads", value: "0".into(), bound: "must be >= 1" }.into()
        );
    }
    let started = Instant::now();
    let records = run_range(cfg, seed, 0, runs, opts)?;
    let wall = started.elapsed().as_secs_f64();
    let summary = Summary::from_records(seed, opts.dispersion_scale, &records, wall);
    Ok(Campaign { records, summary })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_run_has_its_own_reproducible_stream() {
        let cfg = Config::paper();
        let a = dispersed_initial(&cfg, 7, 3, 1.0);
        assert_eq!(a, dispersed_initial(&cfg, 7, 3, 1.0));
        assert_ne!(a, dispersed_initial(&cfg, 7, 4, 1.0));
        assert_ne!(a, dispersed_initial(&cfg, 8, 3, 1.0));
        let nominal = InitialState::nominal(&cfg);
        assert_eq!(dispersed_initial(&cfg, 7, 3, 0.0), nominal);
    }

    #[test]
    fn dispersions_have_the_configured_statistics() {
        let cfg = Config::paper();
        let nominal = InitialState::nominal(&cfg);
        let n = 20_000;
        let (mut sr, mut srr, mut sv2, mut spsi2) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let s = dispersed_initial(&cfg, 1, i, 1.0);
            let dr = s.r - nominal.r;
            sr += dr;
            srr += dr * dr;
            sv2 += (s.v_r - nominal.v_r).powi(2) + (s.v_t - nominal.v_t).powi(2);
            spsi2 += (s.psi - nominal.psi).powi(2);
        }
        let n = n as f64;
        let mean = sr / n;
        let std = (srr / n - mean * mean).sqrt();
        // Sampling error: the mean within 4 sigma/sqrt(n), the std within 4 sigma/sqrt(2n).
        assert!(mean.abs() < 4.0 * 2000.0 / n.sqrt(), "{mean}");
        assert!((std - 2000.0).abs() < 4.0 * 2000.0 / (2.0 * n).sqrt(), "{std}");
        let v_rms = (sv2 / n).sqrt();
        assert!((v_rms - 50.0).abs() < 4.0 * 50.0 / (2.0 * n).sqrt(), "{v_rms}");
        let psi_rms = (spsi2 / n).sqrt().to_degrees();
        assert!((psi_rms - 30.0).abs() < 4.0 * 30.0 / (2.0 * n).sqrt(), "{psi_rms}");
    }
}
