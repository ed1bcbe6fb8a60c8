//! A batch of descents from given starts, flown in parallel: the entry point of the analyses
//! that choose their own initial states (Sobol designs, capture-region grids) instead of drawing
//! them from a campaign's streams.
//!
//! Start `i` of the slice is flown as run `i` (its record's `index`), with the same per-run
//! panic boundary as a campaign: a defect of this software in one run becomes that run's
//! recorded failure ([`crate::FailureReason::Panic`]), a start below the touchdown floor or with
//! a non-finite value is recorded as `invalid_initial`, and the batch goes on. The records come
//! back in slice order, the same bits on any number of threads. With an error model (model
//! §11) start `i` flies with the errors of run `i` of seed 0, as [`crate::fly`] does.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::campaign::montecarlo::{CampaignError, MAX_IN_MEMORY_RUNS, fly_isolated, fly_record, in_pool};
use crate::config::Config;
use crate::error::ConfigError;
use crate::flight::computer::flight_computer;
use crate::flight::record::RunRecord;
use crate::model::draws::RunDraws;
use crate::model::initial::InitialState;

/// Flies one descent from each start of `initials` (at most [`MAX_IN_MEMORY_RUNS`]) in parallel
/// on `threads` worker threads (rayon's global pool when `None`), and returns their records in
/// slice order; record `i` has index `i`. `cancel` stops the batch early
/// ([`CampaignError::Cancelled`]); `progress` is called from the workers with the number of
/// descents done so far.
pub fn fly_batch(
    cfg: &Config,
    initials: &[InitialState],
    threads: Option<usize>,
    progress: Option<&(dyn Fn(usize) + Sync)>,
    cancel: Option<&AtomicBool>,
) -> Result<Vec<RunRecord>, CampaignError> {
    if initials.is_empty() || initials.len() as u64 > MAX_IN_MEMORY_RUNS {
        return Err(ConfigError::Argument {
            name: "initial_states",
            value: format!("{} starts", initials.len()),
            bound: "must hold between 1 and 10000000 starts (MAX_IN_MEMORY_RUNS)".into(),
        }
        .into());
    }
    cfg.validate()?;
    let fsw = flight_computer(cfg).map_err(ConfigError::from)?;
    let cancelled = || cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let done = AtomicUsize::new(0);
    let results: Vec<Option<RunRecord>> = in_pool(threads, || {
        Ok(initials
            .par_iter()
            .enumerate()
            .map(|(i, start)| {
                if cancelled() {
                    return None;
                }
                let draws = RunDraws::with_initial(cfg, 0, i as u64, 1.0, *start);
                let record = fly_isolated(cfg, i as u64, &draws, &fsw, &fly_record);
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(p) = progress {
                    p(n);
                }
                Some(record)
            })
            .collect())
    })?;
    if cancelled() || results.iter().any(Option::is_none) {
        return Err(CampaignError::Cancelled { done: done.load(Ordering::Relaxed) });
    }
    Ok(results.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::montecarlo::{CampaignOptions, run_range};
    use crate::model::draws::dispersed_initial;

    #[test]
    fn a_batch_of_a_campaigns_starts_is_that_campaign() {
        let cfg = Config::default();
        let opts = CampaignOptions { threads: Some(2), ..Default::default() };
        let campaign = run_range(&cfg, 5, 0, 6, &opts).unwrap();
        let starts: Vec<InitialState> = (0..6).map(|i| dispersed_initial(&cfg, 5, i, 1.0)).collect();
        let one = fly_batch(&cfg, &starts, Some(1), None, None).unwrap();
        let two = fly_batch(&cfg, &starts, Some(2), None, None).unwrap();
        assert_eq!(one, campaign);
        assert_eq!(two, campaign);
    }

    #[test]
    fn bad_starts_are_recorded_and_sizes_bounded() {
        let cfg = Config::default();
        let nominal = InitialState::nominal(&cfg);
        let low = InitialState { r: cfg.moon.radius, ..nominal };
        let nan = InitialState { v_r: f64::NAN, ..nominal };
        let records = fly_batch(&cfg, &[low, nominal, nan], Some(2), None, None).unwrap();
        assert_eq!(records.iter().map(|r| r.index).collect::<Vec<_>>(), [0, 1, 2]);
        for i in [0, 2] {
            let code = records[i].failure.as_ref().map(|f| f.code());
            assert_eq!(code, Some("invalid_initial"), "start {i}");
        }
        assert!(records[1].success);
        let e = fly_batch(&cfg, &[], None, None, None).unwrap_err().to_string();
        assert!(e.contains("`initial_states`") && e.contains("10000000"), "{e}");
    }

    #[test]
    fn a_cancelled_batch_says_so() {
        let cfg = Config::default();
        let stop = AtomicBool::new(true);
        let starts = [InitialState::nominal(&cfg); 3];
        let e = fly_batch(&cfg, &starts, Some(1), None, Some(&stop)).unwrap_err();
        assert!(matches!(e, CampaignError::Cancelled { done: 0 }), "{e}");
    }
}
