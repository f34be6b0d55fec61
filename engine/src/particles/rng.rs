//! A small deterministic PRNG: SplitMix64 to seed, xorshift64* to draw. Same seed, same
//! sequence, on every platform.

/// xorshift64* seeded through SplitMix64 (so seeds 0, 1, 2… give unrelated streams).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParticleRng(u64);

impl ParticleRng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        // xorshift must not start at 0.
        Self(if z == 0 { 0x2545_f491_4f6c_dd1d } else { z })
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in `[0, 1)`.
    #[inline]
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Uniform in `[lo, hi)` (`lo` when the range is empty or reversed).
    #[inline]
    pub fn range(&mut self, (lo, hi): (f32, f32)) -> f32 {
        let u = self.unit();
        if hi > lo { lo + (hi - lo) * u } else { lo }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_units_stay_in_range() {
        let (mut a, mut b, mut c) = (
            ParticleRng::new(7),
            ParticleRng::new(7),
            ParticleRng::new(8),
        );
        let xs: Vec<u64> = (0..100).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..100).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..100).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs, "another seed, another stream");
        let mut r = ParticleRng::new(0);
        let mean = (0..10_000)
            .map(|_| r.unit())
            .inspect(|u| assert!((0.0..1.0).contains(u)))
            .sum::<f32>()
            / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02, "uniform: mean {mean}");
    }
}
