//! Counter-based random streams (MODEL §0).
//!
//! Every random choice in hotfrac comes from a [`Stream`] named by the scenario seed and a
//! purpose string (`"radii"`, `"alpha"`, …). A stream is SplitMix64 over a counter, so the i-th
//! value of a stream can also be drawn directly with [`Stream::at`]; parallel code draws by index
//! and gets the same numbers at any thread count.

/// A reproducible stream of random numbers for one purpose.
#[derive(Clone, Debug)]
pub struct Stream {
    key: u64,
    counter: u64,
}

fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn hash_str(s: &str) -> u64 {
    // FNV-1a, then mixed: stable across platforms and releases.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    mix(h)
}

impl Stream {
    /// The stream for `purpose` under `seed`.
    pub fn new(seed: u64, purpose: &str) -> Self {
        Self {
            key: mix(seed ^ hash_str(purpose)),
            counter: 0,
        }
    }

    /// The `index`-th raw 64-bit value of this stream, without advancing it.
    pub fn at(&self, index: u64) -> u64 {
        mix(self
            .key
            .wrapping_add(index.wrapping_mul(0x9e37_79b9_7f4a_7c15)))
    }

    /// Next raw 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        let v = self.at(self.counter);
        self.counter += 1;
        v
    }

    /// Next uniform value in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Next uniform value in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Next standard normal value (Box–Muller, one value per two draws).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.next_f64().max(f64::MIN_POSITIVE);
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_purpose_and_repeat_by_seed() {
        let a: Vec<u64> = (0..4).map(|i| Stream::new(1, "a").at(i)).collect();
        let b: Vec<u64> = (0..4).map(|i| Stream::new(1, "b").at(i)).collect();
        assert_ne!(a, b);
        let mut s = Stream::new(1, "a");
        let c: Vec<u64> = (0..4).map(|_| s.next_u64()).collect();
        assert_eq!(a, c);
    }

    #[test]
    fn uniform_mean_is_half() {
        let mut s = Stream::new(7, "mean");
        let n = 100_000;
        let m: f64 = (0..n).map(|_| s.next_f64()).sum::<f64>() / n as f64;
        assert!((m - 0.5).abs() < 0.005, "{m}");
    }
}
