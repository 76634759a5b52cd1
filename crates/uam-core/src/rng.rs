//! A small seeded random-number generator for the stochastic models (turbulence, sensor
//! noise): xoshiro256++ (Blackman & Vigna) seeded through SplitMix64, and standard normal
//! draws by the Box-Muller transform. Allocation-free and deterministic: the same seed
//! gives the same sequence on every target.

use crate::Real;

/// xoshiro256++ with a cached second normal deviate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    /// A generator whose state is four SplitMix64 outputs of `seed`.
    pub fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            x ^ (x >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
            spare: None,
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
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

    /// Uniform on (0, 1]: the top 53 bits, offset by one so that the logarithm is finite.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal deviate (Box-Muller; the second of each pair is kept for the
    /// next call), computed in `f64` and rounded to `T`.
    pub fn normal<T: Real>(&mut self) -> T {
        if let Some(z) = self.spare.take() {
            return crate::c(z);
        }
        let r = libm::sqrt(-2.0 * libm::log(self.uniform()));
        let (s, c) = libm::sincos(core::f64::consts::TAU * self.uniform());
        self.spare = Some(r * s);
        crate::c(r * c)
    }
}
