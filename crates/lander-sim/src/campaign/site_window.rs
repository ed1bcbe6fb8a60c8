//! The window of landing sites (model §13, `montecarlo --site-window`): the sites the nominal
//! start reaches, and those that 99.9% of a campaign's dispersed starts reach, each start from
//! its no-coast reach to its reach after the coast limit ([`crate::model::site::window`]).

use rayon::prelude::*;

use crate::config::Config;
use crate::model::draws::{Scales, dispersed_initial};
use crate::model::initial::InitialState;
use crate::model::site;

/// The fraction of the dispersed starts whose window a site of [`SiteWindow::dispersed`] lies in.
pub const COVERAGE: f64 = 0.999;

/// The sites a campaign's starts reach, km of surface downrange of the start's ground point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteWindow {
    /// The nominal start's window: (no-coast reach, reach after the coast limit).
    pub nominal: (f64, f64),
    /// Sites within the window of at least [`COVERAGE`] of the dispersed starts: from the
    /// 99.9th percentile of their no-coast reaches to the 0.1th percentile of their reaches
    /// after the coast limit (`None` when no site is).
    pub dispersed: Option<(f64, f64)>,
    /// Dispersed starts whose reach could not be solved (counted as reaching no site).
    pub unsolved: usize,
    /// Dispersed starts.
    pub starts: usize,
}

/// The site window of `runs` dispersed starts of seed `seed` (dispersions scaled by `scales`),
/// with the configuration's coast limit. `None` when the nominal start's reach cannot be solved.
pub fn site_window(cfg: &Config, seed: u64, runs: u64, scales: Scales) -> Option<SiteWindow> {
    let (lo, hi) = site::window(cfg, &InitialState::nominal(cfg))?;
    let windows: Vec<Option<(f64, f64)>> = (0..runs)
        .into_par_iter()
        .map(|i| site::window(cfg, &dispersed_initial(cfg, seed, i, scales.dispersion)))
        .collect();
    let solved: Vec<(f64, f64)> = windows.iter().flatten().copied().collect();
    let n = windows.len();
    let unsolved = n - solved.len();
    // A start that cannot be solved reaches nothing: it counts against both ends.
    let allowed = ((1.0 - COVERAGE) * n as f64).floor() as usize;
    let dispersed = (unsolved <= allowed && !solved.is_empty()).then(|| {
        let spare = allowed - unsolved;
        let mut first: Vec<f64> = solved.iter().map(|w| w.0).collect();
        let mut last: Vec<f64> = solved.iter().map(|w| w.1).collect();
        first.sort_unstable_by(f64::total_cmp);
        last.sort_unstable_by(f64::total_cmp);
        let k = solved.len();
        // Each end may exclude the spare starts (the two ends exclude different starts: the
        // window of a start is hundreds of km wide against a spread of tens).
        (first[k - 1 - spare.min(k - 1)] / 1e3, last[spare.min(k - 1)] / 1e3)
    });
    let dispersed = dispersed.filter(|(a, b)| a <= b);
    Some(SiteWindow { nominal: (lo / 1e3, hi / 1e3), dispersed, unsolved, starts: n })
}
