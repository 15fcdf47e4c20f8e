//! A small, fully specified pseudo-random number generator, so that a synthetic test made
//! with a given seed is the same on every platform and with every version of every crate.
//!
//! - [`SplitMix64`] (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//!   OOPSLA 2014; reference code by S. Vigna, <https://prng.di.unimi.it/splitmix64.c>) expands a
//!   64-bit seed into generator states.
//! - [`Xoshiro256PlusPlus`] (Blackman & Vigna, "Scrambled linear pseudorandom number
//!   generators", ACM TOMS 47(4), 2021; <https://prng.di.unimi.it/xoshiro256plusplus.c>) makes
//!   the stream: period 2^256 - 1, passes BigCrush and PractRand.
//! - [`Xoshiro256PlusPlus::standard_normal`] turns uniforms into N(0, 1) draws with the
//!   Box-Muller transform (Box & Muller, Ann. Math. Stat. 29, 1958), both values of each pair
//!   used, in the order cos, sin.
//!
//! Independent streams for the same seed (one per noise channel, one for the gondola-swing
//! phases) come from [`Xoshiro256PlusPlus::stream`]: the SplitMix64 finaliser of the stream
//! number is XOR-ed into the seed, and four SplitMix64 outputs from that key fill the state.
//! Only integer arithmetic is involved up to the uniform draw, so the integer streams are
//! bit-identical everywhere; the normal draws go through `ln`, `sqrt`, `sin` and `cos`
//! (`sqrt` is exact in IEEE 754, the others are within an ulp on common platforms).

/// Golden-ratio increment of SplitMix64 (2^64 / phi, odd).
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function (a variant of MurmurHash3's 64-bit finaliser).
fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// SplitMix64: a 64-bit state advanced by a constant and hashed. Used here to seed
/// [`Xoshiro256PlusPlus`], as its authors recommend.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first output is `mix(seed + gamma)`, as in the reference code.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN_GAMMA);
        splitmix64_mix(self.state)
    }
}

/// xoshiro256++ 1.0: 256-bit state, 64-bit outputs.
#[derive(Debug, Clone)]
pub struct Xoshiro256PlusPlus {
    state: [u64; 4],
    /// The second value of the last Box-Muller pair, not yet handed out.
    spare_normal: Option<f64>,
}

impl Xoshiro256PlusPlus {
    /// A generator with the given raw state (must not be all zero; used for reference tests).
    pub fn from_state(state: [u64; 4]) -> Self {
        debug_assert!(
            state.iter().any(|&w| w != 0),
            "xoshiro state must not be all zero"
        );
        Self {
            state,
            spare_normal: None,
        }
    }

    /// A generator seeded from a 64-bit seed through [`SplitMix64`].
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut sm = SplitMix64::new(seed);
        let state = [sm.next_u64(), sm.next_u64(), sm.next_u64(), sm.next_u64()];
        // SplitMix64 never yields four zero words in a row from consecutive states (its output
        // function is a bijection of distinct states), so the state is valid.
        Self::from_state(state)
    }

    /// Stream number `stream` of `seed`: independent of the other streams of the same seed.
    pub fn stream(seed: u64, stream: u64) -> Self {
        Self::seed_from_u64(seed ^ splitmix64_mix(stream.wrapping_add(GOLDEN_GAMMA)))
    }

    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.state;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform draw in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform draw in (0, 1] with 53 random bits (safe to take the logarithm of).
    fn uniform_open_zero(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal draw (mean 0, variance 1) by the Box-Muller transform.
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let u1 = self.uniform_open_zero();
        let u2 = self.uniform();
        let radius = (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        self.spare_normal = Some(radius * angle.sin());
        radius * angle.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // First outputs of splitmix64.c for seed 1234567 (also the Rosetta Code task's values).
        let mut sm = SplitMix64::new(1_234_567);
        let expected = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for e in expected {
            assert_eq!(sm.next_u64(), e);
        }
    }

    #[test]
    fn xoshiro256plusplus_matches_the_reference_sequence() {
        // Outputs of xoshiro256plusplus.c from the state {1, 2, 3, 4} (the vector rand_xoshiro
        // and other ports test against).
        let mut rng = Xoshiro256PlusPlus::from_state([1, 2, 3, 4]);
        let expected: [u64; 10] = [
            41_943_041,
            58_720_359,
            3_588_806_011_781_223,
            3_591_011_842_654_386,
            9_228_616_714_210_784_205,
            9_973_669_472_204_895_162,
            14_011_001_112_246_962_877,
            12_406_186_145_184_390_807,
            15_849_039_046_786_891_736,
            10_450_023_813_501_588_000,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
        // And from {0, 0, 0, 1}: the first output is rotl(1, 23) = 0x800000.
        let mut rng = Xoshiro256PlusPlus::from_state([0, 0, 0, 1]);
        assert_eq!(rng.next_u64(), 0x0080_0000);
        assert_eq!(rng.next_u64(), 0x0080_0011);
        assert_eq!(rng.next_u64(), 0x0002_2000_0080_0011);
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = {
            let mut r = Xoshiro256PlusPlus::stream(7, 3);
            (0..100).map(|_| r.next_u64()).collect()
        };
        let b: Vec<u64> = {
            let mut r = Xoshiro256PlusPlus::stream(7, 3);
            (0..100).map(|_| r.next_u64()).collect()
        };
        assert_eq!(a, b);
        for (seed, stream) in [(7, 4), (8, 3), (0, 0)] {
            let mut r = Xoshiro256PlusPlus::stream(seed, stream);
            let c: Vec<u64> = (0..100).map(|_| r.next_u64()).collect();
            assert_ne!(a, c, "seed {seed} stream {stream}");
        }
    }

    #[test]
    fn uniform_draws_lie_in_the_unit_interval_with_the_right_mean() {
        let mut r = Xoshiro256PlusPlus::seed_from_u64(42);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        // Standard error of the mean of U(0,1) is 1/sqrt(12 n) = 9.1e-4; allow 5 of them.
        assert!((sum / n as f64 - 0.5).abs() < 5.0 * 9.2e-4);
    }

    #[test]
    fn normal_draws_have_zero_mean_unit_variance_and_gaussian_tails() {
        let mut r = Xoshiro256PlusPlus::seed_from_u64(2024);
        let n = 200_000;
        let z: Vec<f64> = (0..n).map(|_| r.standard_normal()).collect();
        let mean = z.iter().sum::<f64>() / n as f64;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let sigma_mean = 1.0 / (n as f64).sqrt();
        let sigma_var = (2.0 / n as f64).sqrt();
        assert!(mean.abs() < 5.0 * sigma_mean, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * sigma_var, "variance {var}");
        // P(|z| > 2) = 0.0455 for a Gaussian; the binomial standard error here is 4.7e-4.
        let tail = z.iter().filter(|v| v.abs() > 2.0).count() as f64 / n as f64;
        assert!((tail - 0.0455).abs() < 5.0 * 4.7e-4, "tail fraction {tail}");
    }
}
