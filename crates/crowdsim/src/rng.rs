//! The one random generator of the simulator, and the fixed formulas that turn its
//! integers into the numbers scenes need.
//!
//! The generator is PCG64 (`rand_pcg::Lcg128Xsl64`, PCG-XSL-RR 128/64), a named
//! algorithm with a published reference output, so the same seed gives the same `u64`s
//! on every platform and every version. Nothing here goes through `rand`'s distribution
//! code: floats come from [`SimRng::next_f64`]'s formula, directions from rejection in
//! the unit square, so only `+ - * /` and `sqrt` (all exactly rounded by IEEE 754) are
//! involved and the results are bit-identical everywhere, not just on one `libm`.

use rand_core::Rng;
use rand_pcg::Pcg64;

use crate::Vec2;

/// `2^-53`: the spacing of the doubles in `[0.5, 1)`, hence of [`SimRng::next_f64`].
const INV_2_POW_53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// A seeded PCG64 generator with the simulator's fixed float formulas.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SimRng {
    inner: Pcg64,
}

impl SimRng {
    /// A generator from PCG's `(state, stream)` pair; see [`crate::Scenario::rng`] for
    /// how a scenario name becomes that pair.
    pub fn new(state: u128, stream: u128) -> Self {
        SimRng { inner: Pcg64::new(state, stream) }
    }

    /// The next raw 64-bit output.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// A double uniform on `[0, 1)`: `(x >> 11) * 2^-53`, the top 53 bits of one output.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * INV_2_POW_53
    }

    /// A double uniform on `[lo, hi)`: `lo + (hi - lo) * next_f64()`.
    #[inline]
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// A unit vector with uniformly distributed angle.
    ///
    /// Draws points uniform in `[-1, 1)^2` until one lies inside the unit disc (and not
    /// within `1e-6` of its centre), then normalises it. This avoids `sin`/`cos`, whose
    /// last bit differs between math libraries. Consumes 2 outputs per try; on average
    /// `4/pi` tries.
    pub fn unit_vector(&mut self) -> Vec2 {
        loop {
            let x = self.uniform(-1.0, 1.0);
            let y = self.uniform(-1.0, 1.0);
            let r2 = x * x + y * y;
            if r2 <= 1.0 && r2 > 1e-12 {
                let r = r2.sqrt();
                return Vec2::new(x / r, y / r);
            }
        }
    }
}

/// 64-bit FNV-1a: the hash used for scenario seeds and state digests, chosen because
/// it is a few lines in any language (the Python side recomputes it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fnv1a64(u64);

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv1a64 {
    /// The FNV-1a 64 offset basis.
    pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    /// The FNV-1a 64 prime.
    pub const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// A hasher at the offset basis.
    pub fn new() -> Self {
        Fnv1a64(Self::OFFSET_BASIS)
    }

    /// Feeds bytes: for each, `h ^= byte; h *= PRIME` (wrapping).
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// Feeds a `u64` as its 8 little-endian bytes.
    pub fn write_u64(&mut self, x: u64) {
        self.write(&x.to_le_bytes());
    }

    /// Feeds an `f64` as the 8 little-endian bytes of its bit pattern.
    pub fn write_f64(&mut self, x: f64) {
        self.write_u64(x.to_bits());
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// SplitMix64's step: advances `state` by the golden gamma and returns its mix. Used to
/// spread one 64-bit hash over PCG's 256 bits of seed.
pub(crate) fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
