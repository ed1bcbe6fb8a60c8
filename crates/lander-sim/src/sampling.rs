//! Gaussian draws that are the same bits on every machine.
//!
//! The dispersions are drawn by the Box–Muller transform evaluated with the pure-Rust `libm`:
//! given two uniform draws u1 in (0, 1] and u2 in [0, 1),
//! z1 = sqrt(-2 ln u1) cos(2 pi u2) and z2 = sqrt(-2 ln u1) sin(2 pi u2) are independent
//! standard normal variables. Every operation is IEEE arithmetic or a `libm` function, so a run's
//! dispersions do not depend on the platform's C library. (rand_distr's ziggurat, the usual
//! choice, calls the platform's `exp` and `ln` through num-traits in its wedge and tail draws;
//! its `libm` route is switched off as soon as any crate in the build enables num-traits' `std`,
//! as nalgebra does.)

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

/// One pair of independent standard normal draws by Marsaglia's polar method: uniform points
/// (x, y) of the square [-1, 1)^2 are drawn until 0 < s = x^2 + y^2 < 1 (probability pi / 4 per
/// attempt), then (x, y) sqrt(-2 ln s / s). The same distribution as [`standard_normal_pair`]
/// without its sine and cosine: the measurement noise, drawn at every control cycle, uses it.
/// Every operation is IEEE arithmetic or a `libm` function, so the bits are the same on every
/// machine; the number of uniforms consumed varies (4 / pi pairs on average).
pub fn polar_normal_pair<R: Rng + ?Sized>(rng: &mut R) -> (f64, f64) {
    loop {
        let x = 2.0 * rng.random::<f64>() - 1.0;
        let y = 2.0 * rng.random::<f64>() - 1.0;
        let s = x * x + y * y;
        if s > 0.0 && s < 1.0 {
            let f = libm::sqrt(-2.0 * libm::log(s) / s);
            return (x * f, y * f);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    type Pair = fn(&mut ChaCha8Rng) -> (f64, f64);
    const GENERATORS: [(&str, Pair); 2] =
        [("box-muller", standard_normal_pair::<ChaCha8Rng>), ("polar", polar_normal_pair::<ChaCha8Rng>)];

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

    /// The polar method's first pair of seed 1, stream 0, from its definition: the first point
    /// of the square inside the unit disc, scaled.
    #[test]
    fn the_polar_pair_is_its_formula() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        rng.set_stream(0);
        let (x, y, s) = loop {
            let x = 2.0 * rng.random::<f64>() - 1.0;
            let y = 2.0 * rng.random::<f64>() - 1.0;
            let s = x * x + y * y;
            if s > 0.0 && s < 1.0 {
                break (x, y, s);
            }
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        rng.set_stream(0);
        let (a, b) = polar_normal_pair(&mut rng);
        let f = libm::sqrt(-2.0 * libm::log(s) / s);
        assert_eq!((a.to_bits(), b.to_bits()), ((x * f).to_bits(), (y * f).to_bits()));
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
