//! Reproducible random numbers that do not depend on thread scheduling: each
//! draw is a hash of a seed and the draw's identity (SplitMix64; Steele, Lea and
//! Flood 2014), so particles seeded in parallel come out the same in every run.

/// The SplitMix64 mix of `x`.
#[inline]
pub fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// A stream of uniform numbers in `[0, 1)` identified by `(seed, key)`.
#[derive(Clone, Debug)]
pub struct Stream {
    state: u64,
}

impl Stream {
    /// The stream for `key` under `seed`.
    pub fn new(seed: u64, key: u64) -> Self {
        Self {
            state: mix(seed ^ mix(key)),
        }
    }

    /// The next number in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.state = mix(self.state);
        (self.state >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_distinct_and_uniform() {
        let a: Vec<f64> = (0..5)
            .map({
                let mut s = Stream::new(1, 7);
                move |_| s.next_f64()
            })
            .collect();
        let b: Vec<f64> = (0..5)
            .map({
                let mut s = Stream::new(1, 7);
                move |_| s.next_f64()
            })
            .collect();
        let c: Vec<f64> = (0..5)
            .map({
                let mut s = Stream::new(1, 8);
                move |_| s.next_f64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mut s = Stream::new(3, 0);
        let mean = (0..100_000).map(|_| s.next_f64()).sum::<f64>() / 1e5;
        assert!((mean - 0.5).abs() < 0.005);
    }
}
