//! A small, explicit random number generator: PCG32 (O'Neill 2014, "PCG: A Family of Simple
//! Fast Space-Efficient Statistically Good Algorithms for Random Number Generation"), seeded
//! per pixel and sample so a render is the same for any thread count. No global state.

/// PCG-XSH-RR with 64-bit state: 32-bit outputs, period 2^64 per stream.
///
/// ```
/// use volray::math::Rng;
///
/// let (mut a, mut b) = (Rng::new(7, 1), Rng::new(7, 1));
/// assert_eq!(a.next_u32(), b.next_u32()); // the same seed and stream, the same numbers
/// let u = a.uniform();
/// assert!((0.0..1.0).contains(&u));
/// ```
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    inc: u64,
}

const MULTIPLIER: u64 = 6364136223846793005;

impl Rng {
    /// A generator on stream `stream` (any value) started from `seed`.
    #[must_use]
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Rng {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    /// The generator of sample `sample` of pixel `pixel` in a render seeded with `seed`: the
    /// three are mixed (SplitMix64 finalizer) so neighbouring pixels and samples are unrelated.
    #[must_use]
    pub fn for_sample(seed: u64, pixel: u64, sample: u64) -> Self {
        let a = mix(seed ^ mix(pixel.wrapping_add(0x9e37_79b9_7f4a_7c15)));
        Rng::new(mix(a ^ sample.wrapping_mul(0xd1b5_4a32_d192_ed03)), pixel)
    }

    /// The next 32 random bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(MULTIPLIER).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A uniform float in `[0, 1)` (24 random bits, so never 1).
    #[inline]
    pub fn uniform(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
}

/// SplitMix64's output function (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_uniform_and_roughly_flat() {
        let mut a = Rng::for_sample(1, 2, 3);
        let mut b = Rng::for_sample(1, 2, 3);
        let mut bins = [0u32; 10];
        for _ in 0..100_000 {
            let x = a.uniform();
            assert_eq!(x, b.uniform());
            assert!((0.0..1.0).contains(&x));
            bins[(x * 10.0) as usize] += 1;
        }
        // Each bin expects 10000 with a standard deviation of about 95.
        assert!(bins.iter().all(|&n| (9600..10400).contains(&n)), "{bins:?}");
        assert_ne!(
            Rng::for_sample(1, 2, 3).next_u32(),
            Rng::for_sample(1, 2, 4).next_u32()
        );
    }

    /// The published PCG32 test vector: `pcg32_srandom(42, 54)` in the reference
    /// implementation's demo gives these first outputs.
    #[test]
    fn pcg32_matches_the_reference_implementation() {
        let mut rng = Rng::new(42, 54);
        let first: Vec<u32> = (0..6).map(|_| rng.next_u32()).collect();
        assert_eq!(
            first,
            [
                0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e
            ]
        );
    }

    /// SplitMix64's first output for seed 0 (the state after one golden-ratio increment).
    #[test]
    fn splitmix_finalizer_matches_the_reference() {
        assert_eq!(mix(0x9e37_79b9_7f4a_7c15), 0xe220_a839_7b1d_cdaf);
    }

    /// The per-sample streams are part of the image: a path-traced scene must give the same
    /// bytes in every version, so the seeding is pinned too.
    #[test]
    fn per_sample_seeding_is_pinned() {
        let mut rng = Rng::for_sample(7, 1234, 5);
        let first: Vec<u32> = (0..3).map(|_| rng.next_u32()).collect();
        assert_eq!(first, FOR_SAMPLE_7_1234_5);
    }

    /// `Rng::for_sample(7, 1234, 5)`'s first outputs, computed from the algorithm's definition
    /// (PCG32 and SplitMix64 as published) outside this code.
    const FOR_SAMPLE_7_1234_5: [u32; 3] = [0xb1a6879e, 0x79d29ca7, 0x21e21857];
}
