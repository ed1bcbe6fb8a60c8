//! Campaign statistics: the paper's Tables 1 and 2 and more (the content of `summary.json`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::campaign::f64_bits;
use crate::campaign::sketch::QuantileSketch;
use crate::flight::record::RunRecord;

/// Mean, sample standard deviation, extremes and count of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1 in the denominator; 0 for a single value).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Number of values.
    pub count: usize,
}

impl Stats {
    /// Statistics of the values, `None` for an empty sample.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Stats> {
        let mut acc = StatsAccumulator::default();
        values.into_iter().for_each(|x| acc.push(x));
        acc.stats()
    }
}

/// The most failed-run indices a summary lists (`failed_runs`, the smallest indices);
/// `failed_runs_total` counts them all. Keeps a streaming summary in constant memory.
pub const FAILED_RUNS_CAP: usize = 10_000;

/// Streaming [`Stats`]: Welford's update (one pass, no cancellation), exact extremes. Its serde
/// form (a checkpoint's) keeps every f64 as its bit pattern.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StatsAccumulator {
    n: usize,
    #[serde(with = "f64_bits")]
    mean: f64,
    #[serde(with = "f64_bits")]
    m2: f64,
    #[serde(with = "f64_bits")]
    min: f64,
    #[serde(with = "f64_bits")]
    max: f64,
}

impl Default for StatsAccumulator {
    fn default() -> Self {
        Self { n: 0, mean: 0.0, m2: 0.0, min: f64::INFINITY, max: f64::NEG_INFINITY }
    }
}

impl StatsAccumulator {
    /// Adds one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let delta = x - self.mean;
        self.mean += delta / self.n as f64;
        self.m2 += delta * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
    }

    /// Adds another accumulator's values (Chan et al.'s parallel update): counts and extremes
    /// exact, mean and variance equal to a single pass within rounding (not bit for bit).
    pub fn merge(&mut self, other: &StatsAccumulator) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.n as f64, other.n as f64);
        let n = na + nb;
        let delta = other.mean - self.mean;
        self.mean += delta * nb / n;
        self.m2 += other.m2 + delta * delta * na * nb / n;
        self.n += other.n;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
    }

    /// The statistics so far, `None` before the first value.
    pub fn stats(&self) -> Option<Stats> {
        let n = self.n;
        (n > 0).then(|| Stats {
            mean: self.mean,
            std: if n > 1 { (self.m2 / (n - 1) as f64).sqrt() } else { 0.0 },
            min: self.min,
            max: self.max,
            count: n,
        })
    }
}

/// Touchdown statistics of the centre of mass (paper Table 1), over every run that touched down.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TouchdownStats {
    /// v_r,f, m/s.
    pub v_r: Option<Stats>,
    /// v_t,R,f, m/s.
    pub v_t_rel: Option<Stats>,
    /// psi_f error from vertical, deg.
    pub tilt_deg: Option<Stats>,
    /// psi'_f, deg/s.
    pub rate_deg_s: Option<Stats>,
    /// t_f, s.
    pub time_of_flight_s: Option<Stats>,
    /// Propellant used, kg.
    pub propellant_kg: Option<Stats>,
}

/// Touchdown statistics of one pad (paper Table 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PadStats {
    /// v_r,f of the pad, m/s.
    pub v_r: Option<Stats>,
    /// v_t,R,f of the pad, m/s.
    pub v_t_rel: Option<Stats>,
}

/// Phase-change statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhaseChangeStats {
    /// Duration of phase (a), s.
    pub duration_s: Option<Stats>,
    /// Altitude at the phase change, m.
    pub altitude_m: Option<Stats>,
    /// v_r at the phase change, m/s.
    pub v_r: Option<Stats>,
    /// v_t,R at the phase change, m/s.
    pub v_t_rel: Option<Stats>,
    /// Tilt at the phase change, deg.
    pub tilt_deg: Option<Stats>,
}

/// The percentiles of |miss_m| over the runs that touched down (nearest rank), m: in a summary,
/// from a quantile sketch, each within 1% (or 0.5 mm) of the exact one, the largest exact
/// ([`crate::campaign::sketch`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MissPercentiles {
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.7th percentile (3 sigma of a Gaussian).
    pub p99_7: f64,
    /// Largest.
    pub max: f64,
}

impl MissPercentiles {
    /// The nearest-rank percentiles of `values` (sorted here), `None` when empty.
    pub fn of(mut values: Vec<f64>) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        values.sort_unstable_by(f64::total_cmp);
        let n = values.len();
        let rank = |p: f64| values[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
        Some(MissPercentiles {
            p50: rank(0.5),
            p95: rank(0.95),
            p99: rank(0.99),
            p99_7: rank(0.997),
            max: values[n - 1],
        })
    }

    /// The percentiles of a sketch's values (within its bound of the exact ones, the largest
    /// exact), `None` without values.
    pub fn of_sketch(sketch: &QuantileSketch) -> Option<Self> {
        let q = |p| sketch.quantile(p);
        Some(MissPercentiles {
            p50: q(0.5)?,
            p95: q(0.95)?,
            p99: q(0.99)?,
            p99_7: q(0.997)?,
            max: sketch.max()?,
        })
    }
}

/// What a campaign to a landing site adds to its summary (model §13): `None` without a site.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SiteStats {
    /// The site, km.
    pub site_downrange_km: f64,
    /// The coast before ignition, s.
    pub coast_s: Option<Stats>,
    /// The signed miss at touchdown, m.
    pub miss_m: Option<Stats>,
    /// The miss of the hover point, m.
    pub hover_miss_m: Option<Stats>,
    /// The miss the flight software believes at touchdown, m.
    pub fsw_miss_m: Option<Stats>,
    /// Percentiles of |miss_m|.
    pub abs_miss_m: Option<MissPercentiles>,
    /// Percentiles of |fsw_miss_m|.
    pub abs_fsw_miss_m: Option<MissPercentiles>,
    /// The powered descent: the time of flight from ignition to touchdown, s (the paper's t_f;
    /// `time_of_flight_s` counts the coast too).
    #[serde(default)]
    pub powered_descent_s: Option<Stats>,
    /// Touchdowns within 50 m of the site (|miss_m| <= 50 m, [`SITE_MISS_BOUND_M`]).
    #[serde(default)]
    pub within_50_m: usize,
    /// Runs that gave the site up, counted by reason (`site_given_up`: `latest_ignition`,
    /// `arc_dives`, `short_of_reach`, `finish_turns`, `out_of_range`).
    #[serde(default)]
    pub given_up: BTreeMap<String, usize>,
}

/// The miss a site campaign counts its touchdowns within (`within_50_m`), m.
pub const SITE_MISS_BOUND_M: f64 = 50.0;

fn unit_scale() -> f64 {
    1.0
}

/// Everything `summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Runs flown.
    pub runs: usize,
    /// Campaign seed.
    pub seed: u64,
    /// Dispersion scale factor.
    pub dispersion_scale: f64,
    /// Error-model scale factor (model §11; 1 = the configured errors).
    #[serde(default = "unit_scale")]
    pub error_scale: f64,
    /// Runs that touched down (softly or not).
    pub touchdowns: usize,
    /// Runs that touched down inside the soft envelope.
    pub soft_touchdowns: usize,
    /// Indices of the runs that did not land softly: the smallest [`FAILED_RUNS_CAP`] of them
    /// (all of them unless `failed_runs_total` is larger).
    pub failed_runs: Vec<u64>,
    /// Runs that did not land softly (the length of `failed_runs` before the cap).
    #[serde(default)]
    pub failed_runs_total: usize,
    /// Failures counted by reason code, and the crashes counted by envelope bound missed
    /// (`crash:<bound>`, the bound named by its runs.csv column: `crash:v_r`, `crash:pad2_v_r`,
    /// `crash:rate_deg_s`, ...; a crash that missed several bounds counts in each, so these
    /// add up to at least `crash`).
    pub failures_by_reason: BTreeMap<String, usize>,
    /// Wilson score 95% interval on the probability of a soft touchdown.
    pub success_ci95: [f64; 2],
    /// Wall-clock time of the campaign, s.
    pub wall_time_s: f64,
    /// Throughput, runs per second of wall time.
    pub runs_per_s: f64,
    /// Centre-of-mass statistics at touchdown.
    pub touchdown: TouchdownStats,
    /// Per-pad statistics at touchdown, pads 1-4.
    pub pads: Vec<PadStats>,
    /// The switch from phase (a) to phase (b).
    pub phase_change: PhaseChangeStats,
    /// Side-jet propellant, kg.
    pub jet_propellant_kg: Option<Stats>,
    /// Main-engine switches in phase (b).
    pub engine_switches: Option<Stats>,
    /// Every run of the campaign is in these statistics (false: an interrupted campaign's
    /// finished runs, to be completed with `montecarlo --resume`).
    #[serde(default = "yes")]
    pub complete: bool,
    /// The runs file of the campaign directory: `"csv"` (runs.csv), `"parquet"` (runs.parquet),
    /// `null` for a campaign held in memory.
    #[serde(default)]
    pub format: Option<String>,
    /// Optimality gap of phase (a) (`--optimality`; `None` without it).
    #[serde(default)]
    pub optimality_gap: Option<Stats>,
    /// The landing site's statistics (model §13; absent without a site).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub site: Option<SiteStats>,
}

fn yes() -> bool {
    true
}

/// Wilson score interval for k successes out of n at the normal quantile z.
pub fn wilson_interval(k: usize, n: usize, z: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    // At k = 0 (k = n) the lower (upper) end is 0 (1) exactly; the rounding of centre -/+ half
    // would print 1e-17 (0.9999999999999998).
    let lo = if k == 0 { 0.0 } else { (centre - half).max(0.0) };
    let hi = if k >= n { 1.0 } else { (centre + half).min(1.0) };
    [lo, hi]
}

impl Summary {
    /// Statistics of a campaign's records (in any order; the failed-run list is sorted).
    pub fn from_records(seed: u64, dispersion_scale: f64, records: &[RunRecord], wall_time_s: f64) -> Self {
        let mut acc = SummaryAccumulator::default();
        records.iter().for_each(|r| acc.push(r));
        acc.finish(seed, dispersion_scale, wall_time_s)
    }
}

/// [`Summary`] built one record at a time, in constant memory apart from the failed-run list:
/// what a streaming campaign keeps while its records go to disk. Records pushed in index order
/// give the same bits as [`Summary::from_records`] over the same records.
///
/// Its serde form is a campaign checkpoint's: every f64 as its bit pattern, so a resumed
/// campaign's summary has the same bits as an uninterrupted one's.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SummaryAccumulator {
    runs: usize,
    soft: usize,
    failed_runs: Vec<u64>,
    failures_by_reason: BTreeMap<String, usize>,
    /// Touchdown: v_r, v_t_rel, tilt, rate, time, propellant, jet propellant, engine switches.
    touchdown: [StatsAccumulator; 8],
    /// Pads 1-4: v_r, v_t_rel.
    pads: [[StatsAccumulator; 2]; 4],
    /// Phase change: duration, altitude, v_r, v_t_rel, tilt.
    phase_change: [StatsAccumulator; 5],
    /// Optimality gap.
    optimality_gap: StatsAccumulator,
    /// With a site: the site (km, bits), and coast, miss, hover miss, flight-software miss.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    site: Option<SiteAccumulator>,
}

/// The site statistics of [`SummaryAccumulator`]: the percentiles of |miss| from quantile
/// sketches ([`QuantileSketch`]), a few kilobytes whatever the number of runs.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct SiteAccumulator {
    #[serde(with = "f64_bits")]
    site_downrange_km: f64,
    /// coast_s, miss_m, hover_miss_m, fsw_miss_m.
    stats: [StatsAccumulator; 4],
    /// |miss_m|.
    abs_miss: QuantileSketch,
    /// |fsw_miss_m|.
    abs_fsw_miss: QuantileSketch,
    /// Time of flight from ignition to touchdown.
    #[serde(default)]
    powered_s: StatsAccumulator,
    /// Touchdowns with |miss_m| <= [`SITE_MISS_BOUND_M`].
    #[serde(default)]
    within_bound: usize,
    /// Given-up runs by reason.
    #[serde(default)]
    given_up: BTreeMap<String, usize>,
}

impl SiteAccumulator {
    /// Adds one run's coast, miss, hover miss, flight-software miss, powered descent and the
    /// reason it gave the site up.
    fn push(&mut self, r: &RunRecord) {
        self.push_misses(r.coast_s, r.miss_m, r.hover_miss_m, r.fsw_miss_m);
        if let Some(t) = &r.touchdown {
            self.powered_s.push(t.time_of_flight_s - r.coast_s.unwrap_or(0.0));
        }
        if let Some(reason) = &r.site_given_up {
            *self.given_up.entry(reason.clone()).or_insert(0) += 1;
        }
    }

    /// Adds one run's coast, miss, hover miss and flight-software miss.
    fn push_misses(
        &mut self,
        coast_s: Option<f64>,
        miss_m: Option<f64>,
        hover_miss_m: Option<f64>,
        fsw_miss_m: Option<f64>,
    ) {
        for (a, x) in self.stats.iter_mut().zip([coast_s, miss_m, hover_miss_m, fsw_miss_m]) {
            if let Some(x) = x {
                a.push(x);
            }
        }
        if let Some(x) = miss_m {
            self.abs_miss.push(x.abs());
            self.within_bound += usize::from(x.abs() <= SITE_MISS_BOUND_M);
        }
        if let Some(x) = fsw_miss_m {
            self.abs_fsw_miss.push(x.abs());
        }
    }

    /// Adds another accumulator's runs.
    fn merge(&mut self, other: &SiteAccumulator) {
        self.stats.iter_mut().zip(&other.stats).for_each(|(a, b)| a.merge(b));
        self.abs_miss.merge(&other.abs_miss);
        self.abs_fsw_miss.merge(&other.abs_fsw_miss);
        self.powered_s.merge(&other.powered_s);
        self.within_bound += other.within_bound;
        for (k, v) in &other.given_up {
            *self.given_up.entry(k.clone()).or_insert(0) += v;
        }
    }
}

impl SummaryAccumulator {
    /// Adds one run's record.
    pub fn push(&mut self, r: &RunRecord) {
        self.runs += 1;
        if r.success {
            self.soft += 1;
        } else {
            self.failed_runs.push(r.index);
            self.cap_failed_runs(2 * FAILED_RUNS_CAP);
        }
        if let Some(f) = &r.failure {
            *self.failures_by_reason.entry(f.code().to_string()).or_insert(0) += 1;
            for bound in r.envelope_misses.names() {
                *self.failures_by_reason.entry(format!("{}:{bound}", f.code())).or_insert(0) += 1;
            }
        }
        if let Some(t) = &r.touchdown {
            let values = [
                t.v_r,
                t.v_t_rel,
                t.tilt_deg,
                t.rate_deg_s,
                t.time_of_flight_s,
                t.propellant_kg,
                r.jet_propellant_kg,
                f64::from(r.engine_switches),
            ];
            self.touchdown.iter_mut().zip(values).for_each(|(a, x)| a.push(x));
            for (pad, v) in self.pads.iter_mut().zip(&t.pads) {
                pad[0].push(v.v_r);
                pad[1].push(v.v_t_rel);
            }
        }
        if let Some(p) = &r.phase_change {
            // The duration from thrust onset (the ignition time is 0 without a site).
            let values = [p.time - r.coast_s.unwrap_or(0.0), p.altitude, p.v_r, p.v_t_rel, p.tilt_deg];
            self.phase_change.iter_mut().zip(values).for_each(|(a, x)| a.push(x));
        }
        if let Some(g) = r.optimality_gap {
            self.optimality_gap.push(g);
        }
        if let Some(km) = r.site_downrange_km {
            let site = self
                .site
                .get_or_insert_with(|| SiteAccumulator { site_downrange_km: km, ..Default::default() });
            site.push(r);
        }
    }

    /// Keeps the smallest [`FAILED_RUNS_CAP`] failed-run indices once the list exceeds `limit`
    /// (the order of pushes does not matter).
    fn cap_failed_runs(&mut self, limit: usize) {
        if self.failed_runs.len() > limit {
            self.failed_runs.sort_unstable();
            self.failed_runs.truncate(FAILED_RUNS_CAP);
        }
    }

    /// Adds the runs of another accumulator (a chunk of the same campaign flown elsewhere):
    /// counts, extremes and the failed-run list exact, means and standard deviations within
    /// rounding of one accumulator over all the runs ([`StatsAccumulator::merge`]).
    pub fn merge(&mut self, other: &SummaryAccumulator) {
        self.runs += other.runs;
        self.soft += other.soft;
        self.failed_runs.extend_from_slice(&other.failed_runs);
        self.cap_failed_runs(2 * FAILED_RUNS_CAP);
        for (k, v) in &other.failures_by_reason {
            *self.failures_by_reason.entry(k.clone()).or_insert(0) += v;
        }
        self.touchdown.iter_mut().zip(&other.touchdown).for_each(|(a, b)| a.merge(b));
        for (pa, pb) in self.pads.iter_mut().zip(&other.pads) {
            pa.iter_mut().zip(pb).for_each(|(a, b)| a.merge(b));
        }
        self.phase_change.iter_mut().zip(&other.phase_change).for_each(|(a, b)| a.merge(b));
        self.optimality_gap.merge(&other.optimality_gap);
        if let Some(b) = &other.site {
            let a = self.site.get_or_insert_with(|| SiteAccumulator {
                site_downrange_km: b.site_downrange_km,
                ..Default::default()
            });
            a.merge(b);
        }
    }

    /// Runs pushed so far.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// The campaign's statistics (`complete`, `format`: as for a finished in-memory campaign;
    /// set them for an interrupted one or a campaign directory).
    pub fn finish(mut self, seed: u64, dispersion_scale: f64, wall_time_s: f64) -> Summary {
        self.cap_failed_runs(FAILED_RUNS_CAP);
        self.failed_runs.sort_unstable();
        let runs = self.runs;
        let [v_r, v_t_rel, tilt_deg, rate_deg_s, time, propellant, jet_propellant, switches] =
            self.touchdown.map(|a| a.stats());
        let [duration_s, altitude_m, pc_v_r, pc_v_t_rel, pc_tilt_deg] = self.phase_change.map(|a| a.stats());
        Summary {
            runs,
            seed,
            dispersion_scale,
            error_scale: 1.0,
            touchdowns: self.touchdown[0].n,
            soft_touchdowns: self.soft,
            failed_runs: self.failed_runs,
            failed_runs_total: runs - self.soft,
            failures_by_reason: self.failures_by_reason,
            success_ci95: wilson_interval(self.soft, runs, 1.959_963_984_540_054),
            wall_time_s,
            runs_per_s: if wall_time_s > 0.0 { runs as f64 / wall_time_s } else { 0.0 },
            touchdown: TouchdownStats {
                v_r,
                v_t_rel,
                tilt_deg,
                rate_deg_s,
                time_of_flight_s: time,
                propellant_kg: propellant,
            },
            pads: self
                .pads
                .iter()
                .map(|[v_r, v_t_rel]| PadStats { v_r: v_r.stats(), v_t_rel: v_t_rel.stats() })
                .collect(),
            phase_change: PhaseChangeStats {
                duration_s,
                altitude_m,
                v_r: pc_v_r,
                v_t_rel: pc_v_t_rel,
                tilt_deg: pc_tilt_deg,
            },
            jet_propellant_kg: jet_propellant,
            engine_switches: switches,
            complete: true,
            format: None,
            optimality_gap: self.optimality_gap.stats(),
            site: self.site.map(|s| {
                let [coast_s, miss_m, hover_miss_m, fsw_miss_m] = s.stats.map(|a| a.stats());
                SiteStats {
                    site_downrange_km: s.site_downrange_km,
                    coast_s,
                    miss_m,
                    hover_miss_m,
                    fsw_miss_m,
                    abs_miss_m: MissPercentiles::of_sketch(&s.abs_miss),
                    abs_fsw_miss_m: MissPercentiles::of_sketch(&s.abs_fsw_miss),
                    powered_descent_s: s.powered_s.stats(),
                    within_50_m: s.within_bound,
                    given_up: s.given_up,
                }
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::sketch::tests::{misses, within_bound};

    #[test]
    fn percentiles_are_within_the_stated_bound_of_the_exact_ones() {
        for sigma in [0.01, 1.0, 30.0] {
            let values = misses(200_000, sigma);
            let mut sketch = QuantileSketch::default();
            values.iter().for_each(|&x| sketch.push(x));
            let exact = MissPercentiles::of(values.clone()).unwrap();
            for (p, x) in [(0.5, exact.p50), (0.95, exact.p95), (0.99, exact.p99), (0.997, exact.p99_7)] {
                let est = sketch.quantile(p).unwrap();
                assert!(within_bound(est, x), "sigma {sigma}: p{p}: {est} against the exact {x}");
            }
            assert_eq!(sketch.max(), Some(exact.max));
            assert_eq!(sketch.quantile(1.0), Some(exact.max));
        }
    }

    #[test]
    fn stats_match_the_two_pass_formulas() {
        let xs = [1.0, 2.0, 4.0, 8.0, 16.0];
        let s = Stats::of(xs).unwrap();
        let mean = xs.iter().sum::<f64>() / 5.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 4.0;
        assert!((s.mean - mean).abs() < 1e-14);
        assert!((s.std - var.sqrt()).abs() < 1e-14);
        assert_eq!((s.min, s.max, s.count), (1.0, 16.0, 5));
        assert!(Stats::of(std::iter::empty()).is_none());
        assert_eq!(Stats::of([3.0]).unwrap().std, 0.0);
    }

    #[test]
    fn merged_accumulators_match_one_pass_and_round_trip_bit_for_bit() {
        let xs: Vec<f64> = (0..1000).map(|i| (f64::from(i) * 0.37).sin() * 1e3 + 5.0).collect();
        let (mut a, mut b, mut all) =
            (StatsAccumulator::default(), StatsAccumulator::default(), StatsAccumulator::default());
        xs[..300].iter().for_each(|&x| a.push(x));
        xs[300..].iter().for_each(|&x| b.push(x));
        xs.iter().for_each(|&x| all.push(x));
        a.merge(&b);
        let (m, s) = (a.stats().unwrap(), all.stats().unwrap());
        assert_eq!((m.min, m.max, m.count), (s.min, s.max, s.count));
        assert!((m.mean - s.mean).abs() <= 1e-12 * s.mean.abs() && (m.std - s.std).abs() <= 1e-12 * s.std);
        let empty = StatsAccumulator::default();
        let json = serde_json::to_string(&empty).unwrap();
        let back: StatsAccumulator = serde_json::from_str(&json).unwrap();
        assert_eq!((back.min, back.max), (f64::INFINITY, f64::NEG_INFINITY));
        let back: StatsAccumulator = serde_json::from_str(&serde_json::to_string(&all).unwrap()).unwrap();
        assert_eq!(back, all);
    }

    #[test]
    fn the_failed_run_list_keeps_the_smallest_indices_and_counts_all() {
        let mut acc = SummaryAccumulator::default();
        let n = 3 * FAILED_RUNS_CAP as u64;
        for i in (0..n).rev() {
            acc.runs += 1;
            acc.failed_runs.push(i);
            acc.cap_failed_runs(2 * FAILED_RUNS_CAP);
        }
        assert!(acc.failed_runs.len() <= 2 * FAILED_RUNS_CAP);
        let s = acc.finish(1, 1.0, 0.0);
        assert_eq!(s.failed_runs, (0..FAILED_RUNS_CAP as u64).collect::<Vec<_>>());
        assert_eq!(s.failed_runs_total, n as usize);
    }

    #[test]
    fn wilson_interval_matches_reference_values() {
        // 100/100 at 95%: [1 / (1 + z^2/n), 1] = [0.96301, 1]; 95/100: [0.888250, 0.978456]
        // (the score interval evaluated independently in Python).
        let [lo, hi] = wilson_interval(100, 100, 1.959_963_984_540_054);
        assert!((lo - 0.963_01).abs() < 1e-5 && hi == 1.0, "{lo} {hi}");
        let [lo, hi] = wilson_interval(95, 100, 1.959_963_984_540_054);
        assert!((lo - 0.888_250).abs() < 1e-6 && (hi - 0.978_456).abs() < 1e-6, "{lo} {hi}");
        // Every run soft (none soft): the upper (lower) end is 1 (0) exactly, whatever the
        // rounding of centre +/- half (10/10 gives 0.9999999999999999 without the special case).
        for n in 1..=2_000 {
            assert_eq!(wilson_interval(n, n, 1.959_963_984_540_054)[1], 1.0, "{n}/{n}");
            assert_eq!(wilson_interval(0, n, 1.959_963_984_540_054)[0], 0.0, "0/{n}");
        }
    }

    #[test]
    fn a_site_accumulator_of_a_million_runs_is_within_10_kb() {
        let mut acc = SummaryAccumulator::default();
        let mut site = SiteAccumulator { site_downrange_km: 395.0, ..Default::default() };
        let (misses, fsw) = (
            crate::campaign::sketch::tests::misses(1_000_000, 30.0),
            crate::campaign::sketch::tests::misses(1_000_000, 3.0),
        );
        for (m, f) in misses.iter().zip(&fsw) {
            site.push_misses(Some(20.0), Some(*m), Some(2.0 * m), Some(*f));
        }
        acc.runs = misses.len();
        acc.soft = misses.len();
        let without = serde_json::to_vec(&acc).unwrap().len();
        acc.site = Some(site);
        let with = serde_json::to_vec(&acc).unwrap().len();
        assert!(with <= 10_000, "{with} bytes with a site ({without} without)");
        let p = acc.finish(1, 1.0, 0.0).site.unwrap().abs_miss_m.unwrap();
        let exact = MissPercentiles::of(misses).unwrap();
        assert!((p.p99 - exact.p99).abs() <= 0.01 * exact.p99 * (1.0 + 1e-9), "{p:?} {exact:?}");
        assert_eq!(p.max, exact.max);
        eprintln!("accumulator of 10^6 site runs: {with} bytes ({without} without a site)");
    }
}
