//! Gaussian draws that are the same bits on every machine.
//!
//! The dispersions are drawn by the Box–Muller transform evaluated with the pure-Rust `libm`:
//! given two uniform draws u1 in (0, 1] and u2 in [0, 1),
//! z1 = sqrt(-2 ln u1) cos(2 pi u2) and z2 = sqrt(-2 ln u1) sin(2 pi u2) are independent
//! standard normal variables. Every operation is IEEE arithmetic or a `libm` function, so a run's
//! dispersions do not depend on the platform's C library. (rand_distr's ziggurat, the usual
//! choice, calls the platform's `exp` and `ln` through num-traits in its wedge and tail draws;
//! its `libm` route is switched off as soon as any crate in the build enables num-traits' `std`,
//! as nalgebra does.) The measurement noise, drawn at every control cycle, needs a cheaper
//! method: [`ziggurat_normal`] is the same ziggurat written with `libm`.

use std::sync::LazyLock;

use rand::Rng;

/// One pair of independent standard normal draws (Box–Muller), consuming two `f64` uniforms
/// from `rng`: u1 = 1 - U in (0, 1] (so ln u1 is finite) and u2 = U in [0, 1).
///
/// The largest magnitude reachable is sqrt(-2 ln 2^-53) = 8.57, a tail probability of 1e-17.
pub fn standard_normal_pair<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64) {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    let radius = libm::sqrt(-2.0 * libm::log(u1));
    let (s, c) = libm::sincos(core::f64::consts::TAU * u2);
    (radius * c, radius * s)
}

/// Layers of the ziggurat ([`Ziggurat`]).
const LAYERS: usize = 256;
/// Marsaglia and Tsang's (2000) 256-layer ziggurat for the normal density f(x) = exp(-x^2/2):
/// the start of the tail, R, and the area V of every layer (the base layer includes the tail).
const ZIGGURAT_R: f64 = 3.654_152_885_361_009;
const ZIGGURAT_V: f64 = 0.004_928_673_233_99;

/// The ziggurat's layers: x_0 = V / f(R) (the base layer's width), x_1 = R,
/// x_{i+1} = sqrt(-2 ln(V / x_i + f(x_i))) (each layer of area V), x_256 = 0, and
/// f_i = f(x_i); computed once with `libm`, the same bits on every machine.
#[derive(Debug)]
pub struct Ziggurat {
    x: [f64; LAYERS + 1],
    f: [f64; LAYERS + 1],
}

static ZIGGURAT: LazyLock<Ziggurat> = LazyLock::new(|| {
    let pdf = |x: f64| libm::exp(-0.5 * x * x);
    let mut x = [0.0; LAYERS + 1];
    x[0] = ZIGGURAT_V / pdf(ZIGGURAT_R);
    x[1] = ZIGGURAT_R;
    for i in 2..LAYERS {
        x[i] = libm::sqrt(-2.0 * libm::log(ZIGGURAT_V / x[i - 1] + pdf(x[i - 1])));
    }
    x[LAYERS] = 0.0;
    Ziggurat { x, f: x.map(pdf) }
});

impl Ziggurat {
    /// The layers (computed at the first call).
    pub fn get() -> &'static Ziggurat {
        &ZIGGURAT
    }

    /// One standard normal draw by the ziggurat method (Marsaglia and Tsang 2000, as rand_distr
    /// lays it out): the low 8 bits of one `u64` pick the layer i, its upper 52 bits a uniform
    /// u in [-1, 1), and x = u x_i is accepted at once when |x| < x_{i+1}, 98.8% of draws. The
    /// wedges are accepted against f itself; the base layer's tail beyond R is drawn by
    /// Marsaglia's (1964) method. About one `u64` and a dozen operations per draw; every
    /// operation is IEEE arithmetic or a `libm` function, so the bits are the same on every
    /// machine. The measurement noise, drawn at every control cycle, uses it.
    #[inline]
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        let (i, u, x) = self.point(rng.next_u64());
        if x.abs() < self.x[i + 1] { x } else { self.sample_outside(rng, i, u, x) }
    }

    /// The layer i, the uniform u in [-1, 1) and the point u x_i of one `u64`:
    /// u = 2 + (bits >> 12) 2^-51 - 3, exactly.
    #[inline]
    fn point(&self, bits: u64) -> (usize, f64, f64) {
        let i = (bits & 0xff) as usize;
        let u = f64::from_bits((bits >> 12) | 0x4000_0000_0000_0000) - 3.0;
        (i, u, u * self.x[i])
    }

    /// The rest of [`Ziggurat::sample`] when a point falls outside its layer's core.
    #[cold]
    fn sample_outside<R: Rng + ?Sized>(&self, rng: &mut R, i: usize, u: f64, x: f64) -> f64 {
        let (mut i, mut u, mut x) = (i, u, x);
        loop {
            if i == 0 {
                return ziggurat_tail(rng, u);
            }
            if self.f[i + 1] + (self.f[i] - self.f[i + 1]) * rng.random::<f64>() < libm::exp(-0.5 * x * x) {
                return x;
            }
            (i, u, x) = self.point(rng.next_u64());
            if x.abs() < self.x[i + 1] {
                return x;
            }
        }
    }
}

/// One standard normal draw by [`Ziggurat::sample`].
pub fn ziggurat_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    Ziggurat::get().sample(rng)
}

/// A draw from the normal tail beyond R, with the sign of `u` (Marsaglia 1964): with
/// x = -ln(U1) / R and y = -ln(U2), U1 and U2 uniform on (0, 1], accept R + x when 2 y > x^2.
fn ziggurat_tail<R: Rng + ?Sized>(rng: &mut R, u: f64) -> f64 {
    loop {
        let x = -libm::log(1.0 - rng.random::<f64>()) / ZIGGURAT_R;
        let y = -libm::log(1.0 - rng.random::<f64>());
        if 2.0 * y > x * x {
            return if u < 0.0 { -(ZIGGURAT_R + x) } else { ZIGGURAT_R + x };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngCore, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    type Pair = fn(&mut ChaCha8Rng) -> (f64, f64);
    fn ziggurat_pair(rng: &mut ChaCha8Rng) -> (f64, f64) {
        (ziggurat_normal(rng), ziggurat_normal(rng))
    }
    const GENERATORS: [(&str, Pair); 2] =
        [("box-muller", standard_normal_pair::<ChaCha8Rng>), ("ziggurat", ziggurat_pair)];

    fn draws(pair: Pair, n: usize) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let mut v = Vec::with_capacity(n);
        while v.len() < n {
            let (a, b) = pair(&mut rng);
            v.push(a);
            v.push(b);
        }
        v
    }

    /// Phi(x) = (1 + erf(x / sqrt 2)) / 2.
    fn phi(x: f64) -> f64 {
        0.5 * (1.0 + libm::erf(x / core::f64::consts::SQRT_2))
    }

    #[test]
    fn draws_follow_the_standard_normal() {
        for (name, pair) in GENERATORS {
            follows_the_standard_normal(name, draws(pair, 400_000));
        }
    }

    fn follows_the_standard_normal(name: &str, mut v: Vec<f64>) {
        let n = v.len();
        let nf = n as f64;
        let mean = v.iter().sum::<f64>() / nf;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / nf;
        let kurt = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / nf / (var * var);
        // Sampling errors: mean 1/sqrt(n), variance sqrt(2/n), kurtosis sqrt(24/n); 5 sigma.
        assert!(mean.abs() < 5.0 / nf.sqrt(), "{name}: mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(), "{name}: variance {var}");
        assert!((kurt - 3.0).abs() < 5.0 * (24.0 / nf).sqrt(), "{name}: kurtosis {kurt}");
        // Kolmogorov-Smirnov against Phi: the 0.1% critical value is 1.95 / sqrt(n).
        v.sort_by(f64::total_cmp);
        let d = v
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let f = phi(x);
                (f - i as f64 / nf).abs().max(((i + 1) as f64 / nf - f).abs())
            })
            .fold(0.0, f64::max);
        assert!(d < 1.95 / nf.sqrt(), "{name}: KS distance {d}");
        // The 3-sigma tails hold 0.27% of the mass.
        let tail = v.iter().filter(|x| x.abs() > 3.0).count() as f64 / nf;
        let p = 2.0 * (1.0 - phi(3.0));
        assert!((tail - p).abs() < 5.0 * (p * (1.0 - p) / nf).sqrt(), "{name}: tail {tail} vs {p}");
    }

    #[test]
    fn the_two_draws_of_a_pair_are_uncorrelated() {
        let n = 200_000;
        for (name, pair) in GENERATORS {
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let (mut sab, mut sa2b2) = (0.0, 0.0);
            for _ in 0..n {
                let (a, b) = pair(&mut rng);
                sab += a * b;
                sa2b2 += a * a * b * b;
            }
            let nf = n as f64;
            // E[ab] = 0 with sd 1/sqrt(n); E[a^2 b^2] = 1 for independent draws (sd sqrt(8/n)),
            // 3 if they were the same variable.
            assert!((sab / nf).abs() < 5.0 / nf.sqrt(), "{name}: {}", sab / nf);
            assert!((sa2b2 / nf - 1.0).abs() < 5.0 * (8.0 / nf).sqrt(), "{name}: {}", sa2b2 / nf);
        }
    }

    /// The layers against rand_distr's table (generated in double precision by its
    /// `ziggurat_tables.py`): x_0, R and the last before 0; and the equal areas.
    #[test]
    fn the_ziggurat_layers_have_equal_areas() {
        let z = &*ZIGGURAT;
        let table = [(0, 3.910_757_959_537_09), (1, 3.654_152_885_361_009), (255, 0.215_241_895_913_273_8)];
        for (i, x) in table {
            assert!((z.x[i] - x).abs() <= 4.0 * f64::EPSILON * x, "x_{i} = {} against {x}", z.x[i]);
        }
        // Each layer above the base: x_i (f_{i+1} - f_i) = V; the top one, closed at x = 0,
        // to 1e-9 of V (the published R and V agree to that: its area is V - 4.9e-12, as in
        // rand_distr's table); the base: R f(R) + the tail = V.
        for i in 1..LAYERS {
            let area = z.x[i] * (z.f[i + 1] - z.f[i]);
            let tol = if i + 1 == LAYERS { 1e-11 } else { 1e-15 };
            assert!((area - ZIGGURAT_V).abs() < tol, "layer {i}: area {area}");
        }
        let tail = (core::f64::consts::PI / 2.0).sqrt() * libm::erfc(ZIGGURAT_R / core::f64::consts::SQRT_2);
        assert!((ZIGGURAT_R * z.f[1] + tail - ZIGGURAT_V).abs() < 1e-12);
        assert_eq!((z.x[LAYERS], z.f[LAYERS]), (0.0, 1.0));
    }

    /// The tail beyond R holds its share: P(|x| > R) = erfc(R / sqrt 2) = 2.58e-4; and the
    /// tail's own draws (the base layer's rejections) follow the normal beyond R.
    #[test]
    fn the_ziggurat_tail_has_its_mass() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 4_000_000;
        let beyond: Vec<f64> =
            (0..n).map(|_| ziggurat_normal(&mut rng)).filter(|x| x.abs() > ZIGGURAT_R).collect();
        let p = libm::erfc(ZIGGURAT_R / core::f64::consts::SQRT_2);
        let nf = n as f64;
        let share = beyond.len() as f64 / nf;
        assert!((share - p).abs() < 5.0 * (p / nf).sqrt(), "tail share {share} against {p}");
        // Beyond R, P(|x| > R + 0.5 | |x| > R) = erfc((R + 0.5) / sqrt 2) / erfc(R / sqrt 2).
        let q = libm::erfc((ZIGGURAT_R + 0.5) / core::f64::consts::SQRT_2) / p;
        let k = beyond.len() as f64;
        let far = beyond.iter().filter(|x| x.abs() > ZIGGURAT_R + 0.5).count() as f64 / k;
        assert!((far - q).abs() < 5.0 * (q * (1.0 - q) / k).sqrt(), "{far} against {q}");
        assert!(beyond.iter().any(|x| *x < 0.0) && beyond.iter().any(|x| *x > 0.0));
    }

    /// The ziggurat's first draw of seed 1, stream 0, from its definition: the layer and the
    /// uniform of the first `u64`.
    #[test]
    fn the_ziggurat_draw_is_its_formula() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        rng.set_stream(0);
        let bits = rng.next_u64();
        let (i, u) = ((bits & 0xff) as usize, ((bits >> 12) as f64) * 2f64.powi(-51) - 1.0);
        let z = &*ZIGGURAT;
        assert!((u * z.x[i]).abs() < z.x[i + 1], "the first draw of this seed is accepted at once");
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        rng.set_stream(0);
        assert_eq!(ziggurat_normal(&mut rng).to_bits(), (u * z.x[i]).to_bits());
    }

    /// The first pair of stream 0 of seed 1, bit for bit: ChaCha8 and libm are the same on
    /// every platform, so this holds on any machine (a change of generator or formula breaks it).
    #[test]
    fn the_draws_are_the_same_bits_everywhere() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        rng.set_stream(0);
        let u = [rng.random::<f64>(), rng.random::<f64>()];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        rng.set_stream(0);
        let (a, b) = standard_normal_pair(&mut rng);
        let radius = libm::sqrt(-2.0 * libm::log(1.0 - u[0]));
        assert_eq!(a.to_bits(), (radius * libm::cos(core::f64::consts::TAU * u[1])).to_bits());
        assert_eq!(b.to_bits(), (radius * libm::sin(core::f64::consts::TAU * u[1])).to_bits());
        assert_eq!((a.to_bits(), b.to_bits()), GOLDEN);
    }

    /// Bits of the first pair of seed 1, stream 0 (0.8881529718908301, 0.4910583485874152),
    /// recorded from this implementation on x86_64 Linux.
    const GOLDEN: (u64, u64) = (0x3fec_6bbf_c803_b8ea, 0x3fdf_6d7f_fee7_15f9);
}
