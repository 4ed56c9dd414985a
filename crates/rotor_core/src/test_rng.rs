//! The unit tests' random numbers: a small deterministic generator (xorshift), so that the tests
//! need no crate and repeat exactly.

/// xorshift64 with the given nonzero seed; [`Rng::next`] is uniform in [−1, 1).
pub struct Rng(pub u64);

impl Rng {
    /// The next number in [−1, 1).
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
