//! The seedable random number generator of the environment.
//!
//! Xoshiro256++ from `rand_xoshiro`: small, fast and identical on every
//! target, so an episode is a pure function of its seed.

use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::math::Real;

/// A seeded stream of random numbers.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnvRng(Xoshiro256PlusPlus);

impl EnvRng {
    /// A generator whose whole stream is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        Self(Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    /// The next raw 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in `[0, 1)`, with 24 random bits (the f32 mantissa).
    #[inline]
    pub fn unit(&mut self) -> Real {
        (self.next_u64() >> 40) as Real * (1.0 / (1u64 << 24) as Real)
    }

    /// Uniform in `[lo, hi)` (or exactly `lo` when `lo == hi`).
    #[inline]
    pub fn uniform(&mut self, lo: Real, hi: Real) -> Real {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in `0..n`; `0` when `n == 0`.
    ///
    /// Lemire's multiply-shift: a bias below 2^-32 for the small `n` we use.
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_ranges_hold() {
        let (mut a, mut b) = (EnvRng::new(7), EnvRng::new(7));
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
            let u = a.uniform(-2.0, 2.0);
            assert!((-2.0..2.0).contains(&u), "{u}");
            assert!(a.below(13) < 13);
            b.uniform(0.0, 1.0);
            b.below(1);
        }
        assert_eq!(a.below(0), 0);
        assert_ne!(EnvRng::new(1).next_u64(), EnvRng::new(2).next_u64());
    }
}
