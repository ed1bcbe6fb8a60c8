//! A quantile sketch in constant memory: the percentiles of a site campaign's |miss| without
//! keeping every run's miss.
//!
//! The values are counted in logarithmic buckets (the scheme of DDSketch, Masson, Rim & Lee,
//! VLDB 2019): bucket `i` holds the values in `(MIN_VALUE g^(i-1), MIN_VALUE g^i]` with
//! `g = (1 + a) / (1 - a)`, and stands for `2 MIN_VALUE g^i / (g + 1)`, which is within the
//! relative error `a` ([`RELATIVE_ERROR`]) of every value of the bucket. Values below
//! [`MIN_VALUE`] share one bucket (0 included: within `MIN_VALUE / 2` absolutely); values above
//! [`MAX_VALUE`], and non-finite ones, one more (it stands for the exact largest value). A
//! nearest-rank percentile is then within `max(a x, MIN_VALUE / 2)` of the exact one `x`.
//!
//! At most [`BUCKETS`] counts, whatever the number of values; the buckets are a pure function of
//! the values (the logarithm is the pure-Rust `libm`'s, never the platform's), and two sketches
//! merge by adding their counts: the same bits in any order or chunking.

use serde::{Deserialize, Serialize};

use crate::campaign::f64_bits;

/// The relative error of a percentile (1%).
pub const RELATIVE_ERROR: f64 = 0.01;

/// The smallest value told apart from 0, m (1 mm).
pub const MIN_VALUE: f64 = 1e-3;

/// The largest value in a bucket of its own, m (10^7 m).
pub const MAX_VALUE: f64 = 1e7;

/// The ratio of two successive bucket bounds.
const GAMMA: f64 = (1.0 + RELATIVE_ERROR) / (1.0 - RELATIVE_ERROR);

/// The number of logarithmic buckets from [`MIN_VALUE`] to [`MAX_VALUE`].
pub const BUCKETS: usize = 1153;

/// Counts of values in logarithmic buckets, and their exact largest value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QuantileSketch {
    /// Values counted.
    count: u64,
    /// Values below [`MIN_VALUE`].
    zero: u64,
    /// The bucket of `counts[0]`.
    offset: usize,
    /// Counts of the buckets `offset..offset + counts.len()` (from the lowest bucket counted to
    /// the highest).
    counts: Vec<u64>,
    /// Values above [`MAX_VALUE`] or not finite.
    overflow: u64,
    /// The largest finite value.
    #[serde(with = "f64_bits")]
    max: f64,
}

impl Default for QuantileSketch {
    fn default() -> Self {
        QuantileSketch {
            count: 0,
            zero: 0,
            offset: 0,
            counts: Vec::new(),
            overflow: 0,
            max: f64::NEG_INFINITY,
        }
    }
}

/// Where a value is counted.
enum Slot {
    Zero,
    Bucket(usize),
    Overflow,
}

fn slot(x: f64) -> Slot {
    if x < MIN_VALUE {
        Slot::Zero
    } else if x <= MAX_VALUE {
        let i = libm::ceil(libm::log(x / MIN_VALUE) / libm::log(GAMMA)) as usize;
        Slot::Bucket(i.min(BUCKETS - 1))
    } else {
        Slot::Overflow
    }
}

/// The value bucket `i` stands for.
fn representative(i: usize) -> f64 {
    2.0 * MIN_VALUE * libm::pow(GAMMA, i as f64) / (GAMMA + 1.0)
}

impl QuantileSketch {
    /// Counts `x` (>= 0; a negative value counts as 0, NaN and infinities as above
    /// [`MAX_VALUE`]).
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        if x.is_finite() {
            self.max = self.max.max(x);
        }
        match slot(x) {
            Slot::Zero if !x.is_nan() => self.zero += 1,
            Slot::Bucket(i) => self.add(i, 1),
            _ => self.overflow += 1,
        }
    }

    /// Adds `n` to the count of bucket `i`, widening the range of counts as needed.
    fn add(&mut self, i: usize, n: u64) {
        if self.counts.is_empty() {
            self.offset = i;
        }
        if i < self.offset {
            self.counts.splice(0..0, std::iter::repeat_n(0, self.offset - i));
            self.offset = i;
        }
        if i >= self.offset + self.counts.len() {
            self.counts.resize(i - self.offset + 1, 0);
        }
        self.counts[i - self.offset] += n;
    }

    /// Adds the values of `other`: the sketch of both sets of values.
    pub fn merge(&mut self, other: &QuantileSketch) {
        self.count += other.count;
        self.zero += other.zero;
        self.overflow += other.overflow;
        self.max = self.max.max(other.max);
        for (k, &n) in other.counts.iter().enumerate().filter(|(_, n)| **n > 0) {
            self.add(other.offset + k, n);
        }
    }

    /// Values counted.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The nearest-rank `p` quantile (`0 < p <= 1`: the value of rank `ceil(p n)`), within
    /// `max(RELATIVE_ERROR x, MIN_VALUE / 2)` of the exact one `x` (the largest value exact);
    /// `None` without values.
    pub fn quantile(&self, p: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let rank = ((p * self.count as f64).ceil() as u64).clamp(1, self.count);
        if rank == self.count && self.max.is_finite() {
            // The largest value is known exactly.
            return Some(self.max);
        }
        let mut seen = self.zero;
        if rank <= seen {
            return Some((MIN_VALUE / 2.0).min(self.max.max(0.0)));
        }
        for (k, &n) in self.counts.iter().enumerate() {
            seen += n;
            if rank <= seen {
                return Some(representative(self.offset + k).min(self.max));
            }
        }
        Some(self.max)
    }

    /// The largest finite value counted, `None` without one.
    pub fn max(&self) -> Option<f64> {
        self.max.is_finite().then_some(self.max)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// `n` values of |x|, x Gaussian of standard deviation `sigma` with a 1% tail of ten times
    /// that, from a fixed generator (splitmix64).
    pub(crate) fn misses(n: usize, sigma: f64) -> Vec<f64> {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut uniform = move || {
            state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (u, v) = (uniform().max(1e-300), uniform());
                let g = libm::sqrt(-2.0 * libm::log(u)) * libm::cos(std::f64::consts::TAU * v);
                let s = if uniform() < 0.01 { 10.0 * sigma } else { sigma };
                (g * s).abs()
            })
            .collect()
    }

    /// Whether `estimate` is within the sketch's stated bound of `exact`.
    pub(crate) fn within_bound(estimate: f64, exact: f64) -> bool {
        (estimate - exact).abs() <= (RELATIVE_ERROR * exact).max(MIN_VALUE / 2.0) * (1.0 + 1e-9)
    }

    #[test]
    fn the_bucket_count_covers_the_range() {
        let top = libm::ceil(libm::log(MAX_VALUE / MIN_VALUE) / libm::log(GAMMA)) as usize;
        assert_eq!(top + 1, BUCKETS);
        assert!(representative(BUCKETS - 1) >= MAX_VALUE * (1.0 - RELATIVE_ERROR));
    }

    #[test]
    fn every_rank_is_within_the_bound_and_extremes_are_counted() {
        let mut values = [0.0, 2e-4, 1e-3, 1.0, 5.0, 5e6, 1e7, 3e7];
        let mut sketch = QuantileSketch::default();
        values.iter().for_each(|&x| sketch.push(x));
        values.sort_unstable_by(f64::total_cmp);
        for (k, &x) in values.iter().enumerate() {
            let p = (k + 1) as f64 / values.len() as f64;
            let est = sketch.quantile(p).unwrap();
            assert!(within_bound(est, x) || (x > MAX_VALUE && est == x), "rank {}: {est} against {x}", k + 1);
        }
        let mut odd = QuantileSketch::default();
        odd.push(f64::NAN);
        odd.push(f64::INFINITY);
        assert_eq!((odd.count(), odd.overflow, odd.max()), (2, 2, None));
        assert_eq!(QuantileSketch::default().quantile(0.5), None);
    }

    #[test]
    fn merging_in_any_chunking_gives_the_same_sketch() {
        let values = misses(30_000, 5.0);
        let mut whole = QuantileSketch::default();
        values.iter().for_each(|&x| whole.push(x));
        for chunk in [1, 7, 4096] {
            let mut merged = QuantileSketch::default();
            for c in values.chunks(chunk).rev() {
                let mut part = QuantileSketch::default();
                c.iter().for_each(|&x| part.push(x));
                merged.merge(&part);
            }
            assert_eq!(merged, whole, "chunks of {chunk}");
        }
        let json = serde_json::to_string(&whole).unwrap();
        assert_eq!(serde_json::from_str::<QuantileSketch>(&json).unwrap(), whole);
    }
}
