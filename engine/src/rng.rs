//! Seeded, deterministic randomness for the engine: the same seed gives the same numbers, bit
//! for bit, on every platform and every run. Golden images, scatters, generated terrain and
//! particle streams are made from these numbers, so no sequence here may ever change.
//!
//! - [`Rng`]: xorshift64* (shifts 12, 25, 27; multiplier `0x2545_F491_4F6C_DD1D`). Two ways to
//!   start it: [`Rng::new`] mixes the seed through one step of [`SplitMix64`] (seeds 0, 1, 2…
//!   give unrelated streams; particles and terrain generation), [`Rng::from_state`] takes the
//!   64-bit state as it is (scene scatters, which make their state from the seed themselves).
//! - [`SplitMix64`]: Steele, Lea and Flood's generator, the mix behind [`Rng::new`].
//! - [`lattice`]: a hash of an integer lattice point and a seed to `[0, 1)`, for value noise.
//!
//! Depends on nothing else in the crate.

/// The golden-ratio increment of [`SplitMix64`].
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The multiplier of xorshift64*'s output; also the state [`Rng`] uses instead of 0.
const XORSHIFT_STAR: u64 = 0x2545_F491_4F6C_DD1D;

/// SplitMix64: a counter stepped by the golden ratio, each step mixed into 64 random bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator whose counter starts at `state` (the first draw mixes `state` plus the step).
    pub const fn new(state: u64) -> Self {
        Self(state)
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN_GAMMA);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

/// xorshift64*: 64 bits of state, a 64-bit draw, floats from its top 24 bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rng(u64);

impl Rng {
    /// A generator for `seed`, mixed through [`SplitMix64`] first, so nearby seeds give
    /// unrelated streams.
    pub fn new(seed: u64) -> Self {
        Self::from_state(SplitMix64::new(seed).next_u64())
    }

    /// A generator whose state is `state`, unmixed. xorshift never leaves 0, so a state of 0
    /// is replaced by a fixed non-zero one.
    pub const fn from_state(state: u64) -> Self {
        Self(if state == 0 { XORSHIFT_STAR } else { state })
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(XORSHIFT_STAR)
    }

    /// Uniform in `[0, 1)`: the draw's top 24 bits over 2²⁴ (exact in `f32`).
    #[inline]
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Uniform in `[-1, 1)`.
    #[inline]
    pub fn signed(&mut self) -> f32 {
        self.unit() * 2.0 - 1.0
    }

    /// Uniform in `[lo, hi)` (`lo` when the range is empty or reversed).
    #[inline]
    pub fn range(&mut self, (lo, hi): (f32, f32)) -> f32 {
        let u = self.unit();
        if hi > lo { lo + (hi - lo) * u } else { lo }
    }
}

/// A hash of the lattice point `(ix, iz)` and `seed` to `[0, 1)` (24 bits): the corner values
/// of 2D value noise.
pub fn lattice(ix: i32, iz: i32, seed: u32) -> f32 {
    let mut h = (ix as u32).wrapping_mul(0x8DA6_B343)
        ^ (iz as u32).wrapping_mul(0xD816_3841)
        ^ seed.wrapping_mul(0x1656_67B1);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297A_2D39);
    h ^= h >> 15;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Marsaglia's plain xorshift64 (shifts 13, 7, 17; the draw is the state): the white noise of
/// the terrain level-of-detail tests, kept so that their fields stay the same.
#[cfg(test)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct XorShift64(u64);

#[cfg(test)]
impl XorShift64 {
    /// A generator whose state is `seed` with its lowest bit set (so never 0).
    pub(crate) const fn new(seed: u64) -> Self {
        Self(seed | 1)
    }

    /// Uniform in `[0, 1)`: the new state's top 24 bits over 2²⁴.
    pub(crate) fn unit(&mut self) -> f32 {
        let mut s = self.0;
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        self.0 = s;
        (s >> 40) as f32 / (1u64 << 24) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The expected values below were produced by the generators this module replaced
    // (`ParticleRng`, the scene scatter's xorshift64*, the terrain lattice hash, the LOD tests'
    // noise and the broad-phase tests' SplitMix64), before they were replaced.

    #[test]
    fn new_seeds_through_splitmix64_as_particle_rng_did() {
        let cases: [(u64, u64, [u64; 4], [u32; 3]); 3] = [
            (
                0,
                0xe220_a839_7b1d_cdaf,
                [
                    0x7bbc_b40d_5506_82d0,
                    0xde7f_e413_d00c_c9fd,
                    0xb3c6_3835_3c66_8c91,
                    0xe073_afc0_9491_95fc,
                ],
                [0x3ef7_7968, 0x3f5e_7fe4, 0x3f33_c638],
            ),
            (
                7,
                0x63cb_e1e4_5932_0dd7,
                [
                    0x14ea_a7d1_f828_843a,
                    0x421d_9d8f_ff2d_1844,
                    0x5aa5_48bb_d8c6_01d5,
                    0x8da9_f11a_be19_1404,
                ],
                [0x3da7_5538, 0x3e84_3b3a, 0x3eb5_4a90],
            ),
            (
                42,
                0xbdd7_3226_2feb_6e95,
                [
                    0x31b0_ece7_c4f6_97a2,
                    0x9008_a3b1_cb68_6f03,
                    0x7c71_73ab_d97b_e16f,
                    0x4567_2c8c_8d6b_8c4f,
                ],
                [0x3e46_c3b0, 0x3f10_08a3, 0x3ef8_e2e6],
            ),
        ];
        for (seed, state, draws, units) in cases {
            assert_eq!(Rng::new(seed), Rng(state), "seed {seed}");
            let mut r = Rng::new(seed);
            assert_eq!(draws.map(|_| r.next_u64()), draws, "seed {seed}");
            let mut r = Rng::new(seed);
            assert_eq!(units.map(|_| r.unit().to_bits()), units, "seed {seed}");
        }
    }

    #[test]
    fn from_state_draws_as_the_scatter_generator_did() {
        // A scatter's state is `(seed ^ 0x9E37_79B9_7F4A_7C15) | 1`; then two `unit`s and two
        // `signed`s.
        let cases: [(u64, [u64; 4], [u32; 4]); 3] = [
            (
                0,
                [
                    0x0d83_b3e2_9a21_487a,
                    0x54c4_4c79_f1fe_9d67,
                    0xa845_f342_007a_0e78,
                    0x7d6e_0b87_8a79_4779,
                ],
                [0x3d58_3b30, 0x3ea9_8898, 0x3ea1_17cc, 0xbca4_7d40],
            ),
            (
                5,
                [
                    0x3d66_13d0_3f41_9a0b,
                    0x187e_18d1_ea77_54be,
                    0x86e7_7128_4f17_bc3e,
                    0xdc76_0371_10c7_4d05,
                ],
                [0x3e75_984c, 0x3dc3_f0c0, 0x3d5c_ee20, 0x3f38_ec06],
            ),
            (
                11,
                [
                    0xdd7e_d726_d188_3162,
                    0xa4e9_131d_5fb0_b64f,
                    0x406a_5f42_8409_4dfa,
                    0xbc22_bfd8_ad6e_2eae,
                ],
                [0x3f5d_7ed7, 0x3f24_e913, 0xbefe_5684, 0x3ef0_8afc],
            ),
        ];
        for (seed, draws, floats) in cases {
            let state = (seed ^ 0x9E37_79B9_7F4A_7C15) | 1;
            let mut r = Rng::from_state(state);
            assert_eq!(draws.map(|_| r.next_u64()), draws, "seed {seed}");
            let mut r = Rng::from_state(state);
            let got = [r.unit(), r.unit(), r.signed(), r.signed()].map(f32::to_bits);
            assert_eq!(got, floats, "seed {seed}");
        }
    }

    #[test]
    fn unit_times_the_reciprocal_is_the_division_the_scatter_used() {
        // The scatter (and the LOD tests' noise) divided by 2²⁴, `Rng::unit` multiplies by its
        // reciprocal: both are exact for every 24-bit value, so every float is the same.
        for k in 0..1u32 << 24 {
            let x = k as f32;
            assert_eq!(
                (x * (1.0 / (1u64 << 24) as f32)).to_bits(),
                (x / (1u64 << 24) as f32).to_bits()
            );
        }
    }

    #[test]
    fn from_state_zero_is_not_stuck() {
        let mut r = Rng::from_state(0);
        assert_ne!(r.next_u64(), 0);
        assert_ne!(r.next_u64(), r.next_u64());
    }

    #[test]
    fn splitmix64_draws_as_before() {
        let mut a = SplitMix64::new(0x5EED_0001);
        let want = [
            0x0331_7bb4_875f_b038,
            0xdc1f_e0f7_d1dc_60cc,
            0x753b_132d_e64b_c477,
        ];
        assert_eq!(want.map(|_| a.next_u64()), want);
        let mut b = SplitMix64::new(0xD1CE);
        let want = [
            0x29c2_d060_2618_91fb,
            0xc042_d56e_fd8a_d139,
            0x140c_b338_ef93_3c26,
        ];
        assert_eq!(want.map(|_| b.next_u64()), want);
    }

    #[test]
    fn lattice_hashes_as_the_terrain_colour_noise_did() {
        let cases = [
            ((0, 0, 0), 0x0000_0000),
            ((1, 0, 0), 0x3f69_e294),
            ((0, 1, 0), 0x3f30_354b),
            ((-3, 17, 5), 0x3f4e_d09f),
            ((i32::MIN, i32::MAX, u32::MAX), 0x3e67_e158),
        ];
        for ((x, z, seed), bits) in cases {
            assert_eq!(lattice(x, z, seed).to_bits(), bits, "({x}, {z}, {seed})");
        }
    }

    #[test]
    fn xorshift64_draws_as_the_lod_test_noise_did() {
        for (seed, bits) in [
            (1, [0x0000_0000, 0x3d80_0208, 0x3f1b_1e84, 0x3f75_54f5]),
            (7, [0x0000_0000, 0x3ee0_038e, 0x3f41_581f, 0x3ef1_6f26]),
        ] {
            let mut r = XorShift64::new(seed);
            assert_eq!(bits.map(|_| r.unit().to_bits()), bits, "seed {seed}");
        }
    }

    #[test]
    fn same_seed_same_stream_and_floats_stay_in_range() {
        let (mut a, mut b, mut c) = (Rng::new(7), Rng::new(7), Rng::new(8));
        let xs: Vec<u64> = (0..100).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..100).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..100).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(xs, zs, "another seed, another stream");
        let mut r = Rng::new(0);
        let mean = (0..10_000)
            .map(|_| r.unit())
            .inspect(|u| assert!((0.0..1.0).contains(u)))
            .sum::<f32>()
            / 10_000.0;
        assert!((mean - 0.5).abs() < 0.02, "uniform: mean {mean}");
        for _ in 0..10_000 {
            assert!((-1.0..1.0).contains(&r.signed()));
            assert!((2.0..3.0).contains(&r.range((2.0, 3.0))));
        }
        assert_eq!(r.range((3.0, 2.0)), 3.0, "a reversed range gives lo");
    }
}
