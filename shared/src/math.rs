//! The few helpers glam lacks: cyclic time and ground-plane projections.

use glam::{Quat, Vec3};

/// Wraps a cycle time into `[0, 1)`.
#[inline]
pub fn cyclic(t: f32) -> f32 {
    let r = t.rem_euclid(1.0);
    if r >= 1.0 {
        0.0
    } else {
        r
    }
}

/// The two samples either side of cycle time `t` in a loop of `n`
/// samples (sample `i` at `i / n`) and the fraction between them; `None`
/// for an empty loop or a non-finite time.
#[inline]
pub fn cyclic_samples(n: usize, t: f32) -> Option<(usize, usize, f32)> {
    if n == 0 || !t.is_finite() {
        return None;
    }
    let x = cyclic(t) * n as f32;
    let i = (x.floor() as usize).min(n - 1);
    Some((i, (i + 1) % n, x - i as f32))
}

/// How far forward (in cycle time, `[0, 1)`) `to` lies from `from`.
#[inline]
pub fn cyclic_forward(from: f32, to: f32) -> f32 {
    cyclic(to - from)
}

/// `v` with its height removed: its projection onto the ground plane.
#[inline]
pub fn flat(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// Mean of angles given as cycle times, taken on the circle (so 0.95 and
/// 0.05 average to 0, not 0.5). `None` when they cancel out.
pub fn cyclic_mean(times: impl IntoIterator<Item = f32>) -> Option<f32> {
    let (mut s, mut c) = (0.0f32, 0.0f32);
    for t in times {
        let a = t * std::f32::consts::TAU;
        s += a.sin();
        c += a.cos();
    }
    if s.hypot(c) < 1e-6 {
        return None;
    }
    Some(cyclic(s.atan2(c) / std::f32::consts::TAU))
}

/// The rotation part of a joint's matrix (unit; scale and translation
/// dropped).
pub fn rotation_of(m: &glam::Affine3A) -> Quat {
    m.to_scale_rotation_translation().1.normalize()
}

/// The shortest rotation taking unit vector `from` to unit vector `to`,
/// accurate for tiny angles too. (`glam::Quat::from_rotation_arc` returns
/// the identity below about 1.4 milliradians, which leaves an IK target
/// half a millimetre short on a leg of a metre.) Opposite vectors turn by
/// π about any axis perpendicular to `from`.
pub fn rotation_arc(from: Vec3, to: Vec3) -> Quat {
    let dot = from.dot(to);
    if dot < -1.0 + 1e-6 {
        return Quat::from_axis_angle(from.any_orthonormal_vector(), std::f32::consts::PI);
    }
    let c = from.cross(to);
    Quat::from_xyzw(c.x, c.y, c.z, 1.0 + dot).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cyclic_wraps() {
        assert_eq!(cyclic(1.25), 0.25);
        assert_eq!(cyclic(-0.25), 0.75);
        assert!(cyclic(-1e-9) < 1.0);
        assert!((cyclic_forward(0.9, 0.1) - 0.2).abs() < 1e-6);
        assert!((cyclic_forward(0.1, 0.9) - 0.8).abs() < 1e-6);
    }

    #[test]
    fn cyclic_mean_goes_round_the_circle() {
        let m = cyclic_mean([0.95, 0.05]).unwrap();
        assert!(!(1e-5..=1.0 - 1e-5).contains(&m), "{m}");
        assert!((cyclic_mean([0.2, 0.3]).unwrap() - 0.25).abs() < 1e-5);
        assert!(cyclic_mean([0.0, 0.5]).is_none());
    }

    #[test]
    fn rotation_arc_is_exact_for_tiny_and_opposite_angles() {
        let from = glam::Vec3::new(0.0, -1.0, 0.2).normalize();
        for angle in [1e-5f32, 3e-4, 1e-3, 0.1, 2.0, 3.1] {
            let axis = from.any_orthonormal_vector();
            let to = glam::Quat::from_axis_angle(axis, angle) * from;
            let q = rotation_arc(from, to);
            assert!(
                (q * from - to).length() < 1e-5,
                "{angle}: {}",
                (q * from - to).length()
            );
        }
        let q = rotation_arc(from, -from);
        assert!((q * from + from).length() < 1e-5);
    }
}
