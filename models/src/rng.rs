//! The models' seeded generator: the split protocols' SplitMix64
//! ([`terrabench_core::rng::SplitRng`], Steele, Lea & Flood 2014) with the
//! float-based draws every randomised step here was written against (k-means++ seeding,
//! restarts, the MATLAB kernel-scale subsample, neural batch shuffling), so that each is
//! deterministic given its seed without pulling in `rand`.
//!
//! The bits are SplitRng's; only the conversions are the models' own: [`SplitMix64::next_f64`]
//! takes the top 53 bits (`(u64 >> 11) · 2⁻⁵³`), and [`SplitMix64::below`] scales that
//! uniform (`⌊u · n⌋`), not SplitRng's Lemire rejection, so every seeded fit keeps its draws.

use terrabench_core::rng::SplitRng;

/// SplitMix64 with the models' float-based draws (see the module docs); not cryptographic.
#[derive(Clone, Debug)]
pub struct SplitMix64(SplitRng);

impl SplitMix64 {
    /// A generator from `seed` (the raw SplitMix64 state, as [`SplitRng::new`]).
    pub fn new(seed: u64) -> Self {
        Self(SplitRng::new(seed))
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform integer in `0..n` (`n > 0`), from [`SplitMix64::next_f64`].
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_f64() * n as f64) as usize).min(n.saturating_sub(1))
    }
    /// Standard normal by Box–Muller (the cosine of two uniforms; Hydra's kernel weights).
    pub fn normal(&mut self) -> f64 {
        let u = self.next_f64().max(1e-300);
        let v = self.next_f64();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_splitmix64_with_float_conversions() {
        // The published SplitMix64 outputs for seed 1234567 (as dataset's own test).
        let mut r = SplitMix64::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        let mut a = SplitMix64::new(99);
        let mut b = SplitRng::new(99);
        for n in 1..200usize {
            let bits = b.next_u64();
            assert_eq!(a.clone().next_u64(), bits);
            let u = (bits >> 11) as f64 / (1u64 << 53) as f64;
            assert_eq!(a.clone().next_f64(), u);
            assert_eq!(a.below(n), ((u * n as f64) as usize).min(n - 1));
        }
    }
}
