//! SPEC 3.4: blend weights change smoothly, and cyclic quantities are
//! averaged on the circle.
//!
//! Smoothing is the exact solution of `dw/dt = (target − w) / τ` over one
//! tick: `w ← w + (target − w)(1 − e^{−dt/τ})`. Unlike `w += (target −
//! w)·dt/τ` it does not depend on the frame rate: two ticks of `dt/2`
//! land where one of `dt` does, and it never overshoots however long the
//! tick. A blend of weight vectors that each sum to 1 sums to 1 again, so
//! renormalising only removes rounding.
//!
//! Stance times and other cycle times cannot be averaged as numbers (0.95
//! and 0.05 average to 0.5 that way, half a cycle off); they are averaged
//! as unit vectors at angle 2π·t, and smoothed along the shorter arc.

use crate::math::cyclic;
use crate::Error;
use std::f32::consts::TAU;

/// Default time constant of blend smoothing, seconds (SPEC 4.8: 0.2).
pub const DEFAULT_BLEND_SMOOTHING_S: f32 = 0.2;

/// How far towards its target an exponentially smoothed value gets in
/// `dt` seconds with time constant `tau`: `1 − e^{−dt/τ}`, in [0, 1].
/// `tau` = 0 snaps (1); a `dt` that is not positive and finite, or a `tau`
/// that is negative or not a number, moves nothing (0). An infinite `tau`
/// never moves.
pub fn approach(dt: f32, tau: f32) -> f32 {
    if !(dt.is_finite() && dt > 0.0) || tau.is_nan() || tau < 0.0 {
        return 0.0;
    }
    if tau == 0.0 {
        return 1.0;
    }
    // −expm1(−x) = 1 − e^{−x}, accurate for small dt/τ.
    (-(-dt / tau).exp_m1()).clamp(0.0, 1.0)
}

/// Blend weights smoothed towards a target with a time constant.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightSmoother {
    time_constant_s: f32,
    weights: Vec<f32>,
}

/// Sum of the usable (finite, positive) entries.
fn usable_sum(w: &[f32]) -> f32 {
    w.iter().filter(|x| x.is_finite() && **x > 0.0).sum()
}

/// An entry counted as weight: finite and positive, else 0.
#[inline]
fn usable(x: f32) -> f32 {
    if x.is_finite() && x > 0.0 {
        x
    } else {
        0.0
    }
}

impl WeightSmoother {
    /// Starts at `initial` (normalised) with time constant
    /// `time_constant_s` (≥ 0, finite; 0 means no smoothing). Fails with
    /// [`Error::Invalid`] when there is no weight, no positive finite
    /// entry, or the time constant is unusable.
    pub fn new(initial: &[f32], time_constant_s: f32) -> Result<Self, Error> {
        if !(time_constant_s.is_finite() && time_constant_s >= 0.0) {
            return Err(Error::invalid(format!(
                "blend smoothing time constant is {time_constant_s}; it must be finite and ≥ 0 s"
            )));
        }
        let total = usable_sum(initial);
        if !(total > 0.0 && total.is_finite()) {
            return Err(Error::invalid(
                "blend smoothing needs initial weights with a positive finite sum",
            ));
        }
        Ok(Self {
            time_constant_s,
            weights: initial.iter().map(|w| usable(*w) / total).collect(),
        })
    }

    /// The current weights: in [0, 1], summing to 1.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    pub fn time_constant_s(&self) -> f32 {
        self.time_constant_s
    }

    /// Jumps to `target` (normalised). Returns false and changes nothing
    /// when the target has the wrong length or no usable weight.
    pub fn reset(&mut self, target: &[f32]) -> bool {
        self.step(target, 1.0)
    }

    /// Moves towards `target` (normalised; entries that are negative or not
    /// finite count as 0) over `dt` seconds. Returns false and changes
    /// nothing when the target has the wrong length or no usable weight.
    /// Allocates nothing.
    pub fn update(&mut self, target: &[f32], dt: f32) -> bool {
        self.step(target, approach(dt, self.time_constant_s))
    }

    fn step(&mut self, target: &[f32], k: f32) -> bool {
        let total = usable_sum(target);
        if target.len() != self.weights.len() || !(total > 0.0 && total.is_finite()) {
            return false;
        }
        let mut sum = 0.0;
        for (w, t) in self.weights.iter_mut().zip(target) {
            let t = usable(*t) / total;
            *w = (*w + (t - *w) * k).clamp(0.0, 1.0);
            sum += *w;
        }
        if sum > 0.0 {
            for w in self.weights.iter_mut() {
                *w /= sum;
            }
        }
        true
    }
}

/// Weighted mean of cycle times on the circle: the angle of
/// `Σ wₖ·e^{2πi·tₖ}` as a cycle time. Entries pair up to the shorter
/// slice; weights that are negative or not finite, and times that are not
/// finite, count as weight 0. `None` when the vectors cancel out (or
/// nothing has weight).
pub fn weighted_cyclic_mean(times: &[f32], weights: &[f32]) -> Option<f32> {
    let (mut x, mut y) = (0.0f32, 0.0f32);
    let mut total = 0.0f32;
    for (t, w) in times.iter().zip(weights) {
        if !t.is_finite() {
            continue;
        }
        let w = usable(*w);
        let a = cyclic(*t) * TAU;
        x += w * a.cos();
        y += w * a.sin();
        total += w;
    }
    let length = x.hypot(y);
    if !(total > 0.0 && total.is_finite()) || length.is_nan() || length <= 1.0e-6 * total {
        return None;
    }
    Some(cyclic(y.atan2(x) / TAU))
}

/// Smooths cycle time `current` towards `target` along the shorter arc,
/// exponentially with time constant `tau` over `dt` (see [`approach`]).
/// Frame-rate independent like the weights. A `target` that is not finite
/// leaves `current` (wrapped into [0, 1)); a `current` that is not finite
/// jumps to the target.
pub fn smooth_cyclic(current: f32, target: f32, dt: f32, tau: f32) -> f32 {
    if !target.is_finite() {
        return if current.is_finite() {
            cyclic(current)
        } else {
            0.0
        };
    }
    if !current.is_finite() {
        return cyclic(target);
    }
    // Signed shortest difference, in [−0.5, 0.5).
    let d = cyclic(target - current + 0.5) - 0.5;
    cyclic(current + d * approach(dt, tau))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f32], b: &[f32], tol: f32) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn approach_is_the_exact_exponential() {
        // One time constant: 1 − 1/e.
        assert!((approach(0.2, 0.2) - (1.0 - (-1.0f32).exp())).abs() < 1e-6);
        // Two halves compose to the whole: (1−a)(1−a) = 1 − A.
        let half = approach(0.05, 0.2);
        let whole = approach(0.1, 0.2);
        assert!(((1.0 - half) * (1.0 - half) - (1.0 - whole)).abs() < 1e-6);
        assert_eq!(approach(0.1, 0.0), 1.0);
        for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
            assert_eq!(approach(bad, 0.2), 0.0);
        }
        assert_eq!(approach(0.1, f32::NAN), 0.0);
        assert_eq!(approach(0.1, -1.0), 0.0);
        assert_eq!(approach(0.1, f32::INFINITY), 0.0);
        assert_eq!(approach(1.0e30, 0.2), 1.0);
    }

    #[test]
    fn smoothing_is_frame_rate_independent() {
        let start = [1.0, 0.0, 0.0];
        let target = [0.0, 0.25, 0.75];
        let mut one = WeightSmoother::new(&start, DEFAULT_BLEND_SMOOTHING_S).unwrap();
        let mut two = one.clone();
        assert!(one.update(&target, 1.0 / 30.0));
        assert!(two.update(&target, 1.0 / 60.0));
        assert!(two.update(&target, 1.0 / 60.0));
        assert!(close(one.weights(), two.weights(), 1e-6), "{one:?} {two:?}");
        // And after one time constant 63.2 % of the way.
        let mut s = WeightSmoother::new(&start, 0.2).unwrap();
        for _ in 0..10 {
            s.update(&target, 0.02);
        }
        let k = 1.0 - (-1.0f32).exp();
        let want = [1.0 - k, 0.25 * k, 0.75 * k];
        assert!(close(s.weights(), &want, 1e-5), "{:?}", s.weights());
    }

    #[test]
    fn weights_stay_normalised() {
        let mut s = WeightSmoother::new(&[2.0, 2.0], 0.2).unwrap();
        assert_eq!(s.weights(), &[0.5, 0.5]);
        // An unnormalised target with junk entries is normalised first.
        assert!(s.update(&[f32::NAN, 3.0], 10.0));
        assert!(close(s.weights(), &[0.0, 1.0], 1e-6), "{:?}", s.weights());
        for k in 0..100 {
            let t = [(k as f32 * 0.37).sin().abs(), (k as f32).cos().abs() + 0.1];
            s.update(&t, 0.016);
            let sum: f32 = s.weights().iter().sum();
            assert!((sum - 1.0).abs() < 1e-6);
        }
        // Unusable targets change nothing.
        let before = s.clone();
        assert!(!s.update(&[0.0, 0.0], 0.1));
        assert!(!s.update(&[1.0], 0.1));
        assert!(!s.update(&[-1.0, f32::INFINITY], 0.1));
        assert_eq!(s, before);
        assert!(s.reset(&[1.0, 3.0]));
        assert_eq!(s.weights(), &[0.25, 0.75]);
        // No smoothing: snaps.
        let mut snap = WeightSmoother::new(&[1.0, 0.0], 0.0).unwrap();
        snap.update(&[0.0, 1.0], 0.001);
        assert_eq!(snap.weights(), &[0.0, 1.0]);
        assert!(WeightSmoother::new(&[0.0], 0.2).is_err());
        assert!(WeightSmoother::new(&[], 0.2).is_err());
        assert!(WeightSmoother::new(&[1.0], f32::NAN).is_err());
        assert!(WeightSmoother::new(&[1.0], -0.1).is_err());
    }

    #[test]
    fn cyclic_means_go_round_the_circle() {
        let m = weighted_cyclic_mean(&[0.95, 0.05], &[1.0, 1.0]).unwrap();
        assert!(m.min(1.0 - m) < 1e-5, "{m}");
        // Three quarters of the weight on 0.1, a quarter on 0.3: the
        // angle of 0.75·e^{0.2πi} + 0.25·e^{0.6πi}.
        let m = weighted_cyclic_mean(&[0.1, 0.3], &[0.75, 0.25]).unwrap();
        let (x, y) = (
            0.75 * (0.2 * std::f32::consts::PI).cos() + 0.25 * (0.6 * std::f32::consts::PI).cos(),
            0.75 * (0.2 * std::f32::consts::PI).sin() + 0.25 * (0.6 * std::f32::consts::PI).sin(),
        );
        assert!((m - y.atan2(x) / TAU).abs() < 1e-6, "{m}");
        // Equal weights agree with math::cyclic_mean.
        let a = weighted_cyclic_mean(&[0.2, 0.9, 0.4], &[1.0; 3]).unwrap();
        let b = crate::math::cyclic_mean([0.2, 0.9, 0.4]).unwrap();
        assert!((a - b).abs() < 1e-5);
        assert_eq!(weighted_cyclic_mean(&[0.0, 0.5], &[1.0, 1.0]), None);
        assert_eq!(weighted_cyclic_mean(&[0.3], &[0.0]), None);
        assert_eq!(weighted_cyclic_mean(&[], &[]), None);
        assert_eq!(
            weighted_cyclic_mean(&[f32::NAN, 0.25], &[1.0, 1.0]),
            Some(0.25)
        );
    }

    #[test]
    fn cyclic_smoothing_takes_the_short_way() {
        // From 0.9 to 0.1 goes forwards through 0, never through 0.5.
        let mut t = 0.9;
        for _ in 0..200 {
            t = smooth_cyclic(t, 0.1, 0.01, 0.2);
            assert!(!(0.11..0.89).contains(&t), "{t}");
        }
        assert!((t - 0.1).abs() < 1e-3, "{t}");
        // Frame-rate independent.
        let one = smooth_cyclic(0.9, 0.1, 0.1, 0.2);
        let two = smooth_cyclic(smooth_cyclic(0.9, 0.1, 0.05, 0.2), 0.1, 0.05, 0.2);
        assert!((one - two).abs() < 1e-6, "{one} {two}");
        assert_eq!(smooth_cyclic(0.3, f32::NAN, 0.1, 0.2), 0.3);
        assert_eq!(smooth_cyclic(f32::NAN, 0.25, 0.1, 0.2), 0.25);
    }
}
