//! Deterministic noise for [`DemoOptions::jitter_m`](super::DemoOptions).
//!
//! A counter-based generator (SplitMix64 finaliser over a hash of seed,
//! stream and key): the noise of one key does not depend on how many others
//! were drawn before it, so clips can be generated in any order, and the
//! same cycle key always gets the same offset (the loop stays seamless).

use glam::Vec3;

/// SplitMix64's finaliser: a bijective, well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a over a string, to name a noise stream stably.
pub(super) fn stream(parts: &[&str], index: usize) -> u64 {
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for part in parts {
        for b in part.bytes().chain(std::iter::once(0xFF)) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01B3);
        }
    }
    mix(h ^ index as u64)
}

/// Uniform noise of ± `amplitude` per axis.
#[derive(Clone, Copy, Debug)]
pub(super) struct Jitter {
    seed: u64,
    amplitude: f32,
}

impl Jitter {
    pub(super) fn new(seed: u64, amplitude: f32) -> Self {
        Self { seed, amplitude }
    }

    /// The offset for key `key` of noise stream `stream`.
    pub(super) fn offset(&self, stream: u64, key: u32) -> Vec3 {
        if self.amplitude == 0.0 {
            return Vec3::ZERO;
        }
        let base = mix(self.seed ^ mix(stream ^ mix(u64::from(key))));
        let axis = |i: u64| {
            // 24 random bits map exactly onto [0, 1) in f32.
            let bits = (mix(base.wrapping_add(i)) >> 40) as f32;
            (bits / (1u64 << 24) as f32 * 2.0 - 1.0) * self.amplitude
        };
        Vec3::new(axis(0), axis(1), axis(2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_are_bounded_deterministic_and_vary() {
        let j = Jitter::new(7, 0.002);
        let s = stream(&["biped", "walk"], 0);
        let mut seen = Vec::new();
        for key in 0..500 {
            let o = j.offset(s, key);
            assert!(o.abs().max_element() <= 0.002, "{o}");
            assert_eq!(o, j.offset(s, key));
            seen.push(o);
        }
        // Uniform in ±2 mm: the extremes of 1500 draws come near both ends.
        let max = seen
            .iter()
            .map(|o| o.max_element())
            .fold(f32::MIN, f32::max);
        let min = seen
            .iter()
            .map(|o| o.min_element())
            .fold(f32::MAX, f32::min);
        assert!(max > 0.0019 && min < -0.0019, "{min} {max}");
        assert_ne!(j.offset(s, 3), Jitter::new(8, 0.002).offset(s, 3));
        assert_ne!(j.offset(s, 3), j.offset(stream(&["biped", "walk"], 1), 3));
    }

    #[test]
    fn zero_amplitude_is_exactly_zero() {
        assert_eq!(Jitter::new(1, 0.0).offset(5, 9), Vec3::ZERO);
    }
}
