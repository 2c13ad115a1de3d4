//! Continuous random numbers for the generator, on top of the split protocols' SplitMix64
//! ([`SplitRng`]), so that a synthetic dataset is byte-identical for a seed on every
//! platform and release.
//!
//! Uniforms take the top 53 bits of a draw (`u64 >> 11`, scaled by 2⁻⁵³), the standard
//! conversion to an IEEE double in [0, 1). Gaussians use the Box–Muller transform (Box &
//! Muller, "A note on the generation of random normal deviates", Ann. Math. Stat. 29,
//! 1958): z = √(−2 ln u₁) cos(2π u₂), with u₁ ∈ (0, 1]; the second deviate is discarded
//! so that the sequence never depends on call parity.

use terrabench_core::rng::SplitRng;

/// A deterministic source of uniform and Gaussian deviates.
#[derive(Debug, Clone)]
pub struct Rng(SplitRng);

impl Rng {
    /// An independent stream for one purpose (see [`SplitRng::stream`]).
    pub fn stream(seed: u64, tags: &[u64]) -> Rng {
        Rng(SplitRng::stream(seed, tags))
    }

    /// Next 64 random bits (hash seeds of procedural textures).
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Log-uniform in [lo, hi) (both > 0): for scale parameters such as PSD levels.
    pub fn log_range(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.uniform()).exp()
    }

    /// Standard normal deviate (Box–Muller).
    pub fn gauss(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Normal deviate with mean `mean` and standard deviation `sd`.
    pub fn normal(&mut self, mean: f64, sd: f64) -> f64 {
        mean + sd * self.gauss()
    }

    /// Uniform integer in `0..n`.
    pub fn below(&mut self, n: u64) -> u64 {
        self.0.below(n)
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }
}

/// How one run parameter is drawn, for tables of per-class parameter ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Draw {
    /// Uniform in [lo, hi) ([`Rng::range`]).
    Uniform(f64, f64),
    /// Log-uniform in [lo, hi) ([`Rng::log_range`]).
    LogUniform(f64, f64),
    /// Always 0.0, drawing nothing (a parameter the class does not use).
    Zero,
}

impl Draw {
    /// The parameter's value for this run.
    pub fn sample(self, rng: &mut Rng) -> f64 {
        match self {
            Draw::Uniform(lo, hi) => rng.range(lo, hi),
            Draw::LogUniform(lo, hi) => rng.log_range(lo, hi),
            Draw::Zero => 0.0,
        }
    }

    /// Every parameter of `draws`, drawn in order.
    pub fn sample_all<const N: usize>(draws: [Draw; N], rng: &mut Rng) -> [f64; N] {
        let mut out = [0.0; N];
        for (v, d) in out.iter_mut().zip(draws) {
            *v = d.sample(rng);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_moments_and_uniform_range() {
        let mut r = Rng::stream(7, &[1]);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.gauss()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
        for _ in 0..1000 {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
        }
    }
}
