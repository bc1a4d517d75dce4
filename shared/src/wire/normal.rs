//! Unit vectors (ground normals under the footprints) on the wire: the
//! octahedral map, two `NORMAL_BITS`-bit integers.
//!
//! The map projects the sphere onto the octahedron `|x|+|y|+|z| = 1` and
//! unfolds it onto a square, so the cells are nearly uniform in area and
//! every pair of integers decodes to a valid unit vector (no value can be
//! rejected, nothing to validate). At 12 bits the worst error is about
//! 0.05°, far below what a viewer can show of a ground normal.

use glam::{Vec2, Vec3};

/// Bits per octahedral coordinate.
pub const NORMAL_BITS: u32 = 12;

/// The integer standing for +1: even, so that 0 (a level ground's normal
/// has x = 0) is exact; the top value decodes a hair beyond and is
/// folded like any other.
const MAX: f32 = ((1u32 << NORMAL_BITS) - 2) as f32;

fn sign_not_zero(v: f32) -> f32 {
    if v >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Quantises a direction (any length; zero or non-finite is taken as +Y).
pub fn quantize_normal(n: Vec3) -> [u16; 2] {
    let n = if n.is_finite() && n.length_squared() > 1e-20 {
        n
    } else {
        Vec3::Y
    };
    let p = Vec2::new(n.x, n.y) / (n.x.abs() + n.y.abs() + n.z.abs());
    let p = if n.z < 0.0 {
        Vec2::new(
            (1.0 - p.y.abs()) * sign_not_zero(p.x),
            (1.0 - p.x.abs()) * sign_not_zero(p.y),
        )
    } else {
        p
    };
    let q = |v: f32| ((v * 0.5 + 0.5) * MAX).round().clamp(0.0, MAX) as u16;
    [q(p.x), q(p.y)]
}

/// The unit vector `q` stands for (values above the 12-bit range are
/// masked off, so any input decodes).
pub fn dequantize_normal(q: [u16; 2]) -> Vec3 {
    let mask = (1u16 << NORMAL_BITS) - 1;
    let f = |v: u16| (v & mask) as f32 / MAX * 2.0 - 1.0;
    let (x, y) = (f(q[0]), f(q[1]));
    let z = 1.0 - x.abs() - y.abs();
    let (x, y) = if z < 0.0 {
        (
            (1.0 - y.abs()) * sign_not_zero(x),
            (1.0 - x.abs()) * sign_not_zero(y),
        )
    } else {
        (x, y)
    };
    Vec3::new(x, y, z).normalize_or(Vec3::Y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::test_support::Rng;

    #[test]
    fn round_trip_error_is_tiny_everywhere() {
        let mut rng = Rng(11);
        let mut worst = 0.0f32;
        let mut check = |n: Vec3| {
            let n = n.normalize();
            let back = dequantize_normal(quantize_normal(n));
            assert!((back.length() - 1.0).abs() < 1e-5);
            worst = worst.max(n.angle_between(back).to_degrees());
        };
        for _ in 0..100_000 {
            check(rng.vec3(1.0));
        }
        for n in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
            check(n);
        }
        assert!(worst < 0.08, "{worst}°");
        assert_eq!(dequantize_normal(quantize_normal(Vec3::ZERO)), Vec3::Y);
        assert_eq!(
            dequantize_normal(quantize_normal(Vec3::splat(f32::NAN))),
            Vec3::Y
        );
        // Any integers decode to a unit vector.
        for a in (0..=u16::MAX).step_by(97) {
            let v = dequantize_normal([a, a.wrapping_mul(31)]);
            assert!((v.length() - 1.0).abs() < 1e-5, "{a}: {v}");
        }
    }
}
