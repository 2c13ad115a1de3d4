//! terrabench's one random number generator, fixed forever so that a split file, a
//! model's seeded draws and a bootstrap interval are identical on every platform and
//! release (no dependence on `rand`'s algorithms).
//!
//! Algorithm: SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014): state += 0x9E3779B97F4A7C15, output = mix(state) with the
//! Stafford variant 13 finalizer. Independent streams are derived by hashing the seed
//! with a stream tag (see [`SplitRng::stream`]). Bounded integers use Lemire's
//! multiply-shift with rejection ("Fast random integer generation in an interval", 2019),
//! so they are exactly uniform; shuffles are Fisher–Yates from the last index down.

/// SplitMix64 generator.
#[derive(Debug, Clone)]
pub struct SplitRng {
    state: u64,
}

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The Stafford variant 13 finalizer: a bijective mix of 64 bits (also the sample hash
/// of the dataset's duplicate detector).
pub fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SplitRng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitRng { state: seed }
    }

    /// An independent stream for one purpose: seeded with mix(seed ⊕ mix(tag₀) ⊕ …),
    /// so e.g. the fold assignment of class 2 never shares numbers with class 3's.
    pub fn stream(seed: u64, tags: &[u64]) -> Self {
        let mut s = mix(seed.wrapping_add(GOLDEN));
        for &t in tags {
            s = mix(s ^ mix(t.wrapping_add(GOLDEN)));
        }
        SplitRng::new(s)
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix(self.state)
    }

    /// Uniform integer in `0..n` (`n > 0`).
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "empty range");
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as u64;
            }
        }
    }

    /// Shuffles `items` in place (Fisher–Yates).
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            items.swap(i, j);
        }
    }
}

/// Stream tag from a short ASCII name (its bytes, little-endian, as a `u64`).
pub fn tag(name: &str) -> u64 {
    let mut b = [0u8; 8];
    for (d, s) in b.iter_mut().zip(name.bytes()) {
        *d = s;
    }
    u64::from_le_bytes(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // Reference outputs of SplitMix64 seeded with 1234567 (from the algorithm's
        // published C implementation).
        let mut r = SplitRng::new(1234567);
        let expected = [
            6457827717110365317u64,
            3203168211198807973,
            9817491932198370423,
        ];
        for e in expected {
            assert_eq!(r.next_u64(), e);
        }
    }

    #[test]
    fn below_is_in_range_and_shuffle_is_a_permutation() {
        let mut r = SplitRng::stream(21, &[tag("test")]);
        for n in 1..50 {
            assert!(r.below(n) < n);
        }
        let mut v: Vec<u32> = (0..100).collect();
        r.shuffle(&mut v);
        let mut s = v.clone();
        s.sort();
        assert_eq!(s, (0..100).collect::<Vec<_>>());
        assert_ne!(v, s);
    }
}
