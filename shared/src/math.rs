//! The few helpers glam lacks: cyclic time and ground-plane projections.

use glam::Vec3;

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
}
