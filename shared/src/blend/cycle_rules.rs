//! SPEC 3.2 with the defaults of 4.8: how long the blended cycle lasts at
//! run time, and how far it carries the character.
//!
//! Top to bottom, as the original does it:
//!
//! 1. **Blend.** The blended cycle's frequency is the weighted mean of the
//!    cycles' frequencies (1 / duration), its animated speed the weighted
//!    mean of their native speeds ([`NativeCycle::blend`]).
//! 2. **Stretch.** The character rarely moves at exactly the animated
//!    speed. Keeping the blend's step length (animated speed / frequency)
//!    and changing the duration instead gives
//!    `duration = (1 / frequency) × animated_speed / speed`: slower means
//!    longer steps in time, not shorter ones in space, as people walk.
//!    At zero speed there is nothing to stretch by.
//! 3. **Turning.** One step may turn the character by at most the max step
//!    rotation: `duration ≤ max_step_rotation / angular_speed`.
//! 4. **Accelerating.** One step may change the speed by at most the max
//!    step acceleration: `duration ≤ max_step_acceleration / acceleration`,
//!    but this rule alone never shortens the cycle below half of what it
//!    was, so a jolt does not make the legs flutter. (The original calls
//!    the limit an acceleration and gives it in m/s² although the rule
//!    uses it as the speed change per step; it is a distance per time,
//!    so it scales with the model like every distance, see
//!    [`CycleRules::scaled`].)
//! 5. **Cap.** Never longer than the max step duration.
//!
//! The cycle distance is then `duration × speed`.

use glam::Vec3;

/// The limits of SPEC 3.2; the defaults are the original product's (4.8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CycleRules {
    /// Longest cycle, seconds (default 1.5).
    pub max_step_duration: f32,
    /// Most turning within one cycle, degrees (default 160).
    pub max_step_rotation_deg: f32,
    /// Largest speed change within one cycle, m/s per cycle for a model of
    /// human size (default 5, "5 m/s²" in the original).
    pub max_step_acceleration: f32,
}

impl Default for CycleRules {
    fn default() -> Self {
        Self {
            max_step_duration: 1.5,
            max_step_rotation_deg: 160.0,
            max_step_acceleration: 5.0,
        }
    }
}

/// The weighted blend of the cycles' native timing (step 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NativeCycle {
    /// Weighted mean of 1 / duration over the cycles, Hz; 0 when no cycle
    /// has weight.
    pub frequency_hz: f32,
    /// Weighted mean of the native speeds, m/s.
    pub speed_mps: f32,
}

impl NativeCycle {
    /// Blends cycles `k` with `weights[k]`, `durations_s[k]` and
    /// `speeds_mps[k]` (the slices are read up to the shortest). The
    /// weights are renormalised over the cycles given, so the grounded
    /// pose's share of a blend can be left out; weights that are negative
    /// or not finite and cycles of non-positive or non-finite duration
    /// count as weight 0.
    pub fn blend(weights: &[f32], durations_s: &[f32], speeds_mps: &[f32]) -> Self {
        Self::blend_iter(
            weights
                .iter()
                .zip(durations_s)
                .zip(speeds_mps)
                .map(|((w, d), s)| (*w, *d, *s)),
        )
    }

    /// [`blend`](Self::blend) over `(weight, duration_s, speed_mps)`
    /// triples, for callers that keep them side by side (allocates
    /// nothing).
    pub fn blend_iter(cycles: impl IntoIterator<Item = (f32, f32, f32)>) -> Self {
        let (mut total, mut frequency, mut speed) = (0.0f32, 0.0f32, 0.0f32);
        for (w, d, s) in cycles {
            let usable = w.is_finite() && w > 0.0 && d.is_finite() && d > 0.0 && s.is_finite();
            if usable {
                total += w;
                frequency += w / d;
                speed += w * s.abs();
            }
        }
        if total > 0.0 && frequency.is_finite() && speed.is_finite() {
            Self {
                frequency_hz: frequency / total,
                speed_mps: speed / total,
            }
        } else {
            Self {
                frequency_hz: 0.0,
                speed_mps: 0.0,
            }
        }
    }
}

/// What the character is doing this tick (character or world space, only
/// magnitudes are used).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Ground speed, m/s.
    pub speed_mps: f32,
    /// Turning rate about up, radians per second (sign ignored).
    pub angular_speed_rad_s: f32,
    /// Ground acceleration, m/s² (magnitude).
    pub acceleration_mps2: f32,
}

impl Motion {
    /// From velocity, angular velocity and acceleration vectors in a frame
    /// whose up is +Y: the horizontal parts and the yaw rate.
    pub fn from_vectors(velocity: Vec3, angular_velocity: Vec3, acceleration: Vec3) -> Self {
        Self {
            speed_mps: crate::math::flat(velocity).length(),
            angular_speed_rad_s: angular_velocity.y.abs(),
            acceleration_mps2: crate::math::flat(acceleration).length(),
        }
    }
}

/// The run-time cycle: how long it lasts and how far it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunCycle {
    pub duration_s: f32,
    pub distance_m: f32,
}

/// A non-negative finite value, or 0.
fn sane(x: f32) -> f32 {
    if x.is_finite() {
        x.abs()
    } else {
        0.0
    }
}

impl CycleRules {
    /// The defaults for a model `scale` times human size: the speed-change
    /// limit scales like every distance, durations and angles do not.
    pub fn scaled(scale: f32) -> Self {
        let d = Self::default();
        Self {
            max_step_acceleration: d.max_step_acceleration * sane(scale),
            ..d
        }
    }

    /// The cycle duration for `native` timing while the character does
    /// `motion`, steps 2–5 of the module docs. Always finite and positive
    /// (limits that are not finite or not positive are ignored; an unusable
    /// max step duration falls back to the default).
    pub fn cycle_duration(&self, native: NativeCycle, motion: Motion) -> f32 {
        let max_duration = if self.max_step_duration.is_finite() && self.max_step_duration > 0.0 {
            self.max_step_duration
        } else {
            Self::default().max_step_duration
        };
        let speed = sane(motion.speed_mps);
        let turning = sane(motion.angular_speed_rad_s).to_degrees();
        let acceleration = sane(motion.acceleration_mps2);

        // 1–2. Native duration, stretched so the step length is the blend's.
        let mut duration = if native.frequency_hz.is_finite() && native.frequency_hz > 0.0 {
            1.0 / native.frequency_hz
        } else {
            max_duration
        };
        let animated = sane(native.speed_mps);
        if speed > 0.0 && animated > 0.0 {
            duration *= animated / speed;
        }
        // 3. Turning.
        let max_rotation = self.max_step_rotation_deg;
        if turning > 0.0 && max_rotation.is_finite() && max_rotation > 0.0 {
            duration = duration.min(max_rotation / turning);
        }
        // 4. Accelerating, never below half.
        let max_change = self.max_step_acceleration;
        if acceleration > 0.0 && max_change.is_finite() && max_change > 0.0 {
            duration = (max_change / acceleration)
                .max(0.5 * duration)
                .min(duration);
        }
        // 5. Cap (and guard: a duration of 0 or NaN cannot come out).
        if duration.is_finite() && duration > 0.0 {
            duration.min(max_duration)
        } else if duration.is_finite() {
            f32::MIN_POSITIVE
        } else {
            max_duration
        }
    }

    /// [`cycle_duration`](Self::cycle_duration) and the distance it covers
    /// at the current speed.
    pub fn run_cycle(&self, native: NativeCycle, motion: Motion) -> RunCycle {
        let duration_s = self.cycle_duration(native, motion);
        RunCycle {
            duration_s,
            // Saturates instead of overflowing on absurd speeds.
            distance_m: (duration_s * sane(motion.speed_mps)).min(f32::MAX),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk() -> NativeCycle {
        NativeCycle::blend(&[1.0], &[1.0], &[1.4])
    }

    fn at(speed: f32) -> Motion {
        Motion {
            speed_mps: speed,
            ..Default::default()
        }
    }

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-5
    }

    #[test]
    fn blending_averages_frequency_and_speed() {
        // Walk 1 s at 1.4 m/s, run 0.7 s at 3.5 m/s, half each:
        // frequency (1 + 1/0.7) / 2 = 1.2142857 Hz, speed 2.45 m/s.
        let n = NativeCycle::blend(&[0.5, 0.5], &[1.0, 0.7], &[1.4, 3.5]);
        assert!(close(n.frequency_hz, 1.2142857), "{n:?}");
        assert!(close(n.speed_mps, 2.45), "{n:?}");
        // Unnormalised weights (grounded share left out) give the same.
        assert_eq!(
            n,
            NativeCycle::blend(&[0.25, 0.25], &[1.0, 0.7], &[1.4, 3.5])
        );
        let d = CycleRules::default().cycle_duration(n, at(2.45));
        assert!(close(d, 1.0 / 1.2142857), "{d}");
        // Unusable entries are ignored.
        let m = NativeCycle::blend(&[0.5, f32::NAN, 1.0], &[1.0, 1.0, 0.0], &[1.4, 9.0, 9.0]);
        assert!(
            close(m.frequency_hz, 1.0) && close(m.speed_mps, 1.4),
            "{m:?}"
        );
        assert_eq!(NativeCycle::blend(&[], &[], &[]).frequency_hz, 0.0);
    }

    #[test]
    fn stretching_keeps_the_step_length() {
        let rules = CycleRules::default();
        // At the native speed: the native duration.
        assert!(close(rules.cycle_duration(walk(), at(1.4)), 1.0));
        // Twice as fast: half as long, same 1.4 m per cycle.
        let r = rules.run_cycle(walk(), at(2.8));
        assert!(
            close(r.duration_s, 0.5) && close(r.distance_m, 1.4),
            "{r:?}"
        );
        // 1.2 m/s: 1.4 / 1.2 = 1.1667 s.
        assert!(close(rules.cycle_duration(walk(), at(1.2)), 1.4 / 1.2));
        // Standing still: nothing to stretch by.
        assert!(close(rules.cycle_duration(walk(), at(0.0)), 1.0));
    }

    #[test]
    fn never_longer_than_the_max_step_duration() {
        let rules = CycleRules::default();
        // Half the native speed would be 2 s: capped at 1.5 s.
        assert!(close(rules.cycle_duration(walk(), at(0.7)), 1.5));
        // A 2 s cycle at its own speed: capped too.
        let slow = NativeCycle::blend(&[1.0], &[2.0], &[1.0]);
        assert!(close(rules.cycle_duration(slow, at(1.0)), 1.5));
        // No cycle weight at all: the max step duration.
        let none = NativeCycle::blend(&[0.0], &[1.0], &[1.4]);
        assert!(close(rules.cycle_duration(none, at(1.0)), 1.5));
    }

    #[test]
    fn turning_shortens_the_cycle() {
        let rules = CycleRules::default();
        let turn = |deg_s: f32| Motion {
            speed_mps: 1.4,
            angular_speed_rad_s: deg_s.to_radians(),
            ..Default::default()
        };
        // 180°/s: at most 160° per cycle → 0.8889 s.
        assert!(close(
            rules.cycle_duration(walk(), turn(180.0)),
            160.0 / 180.0
        ));
        // Turning the other way counts the same.
        assert!(close(rules.cycle_duration(walk(), turn(-320.0)), 0.5));
        // 100°/s would allow 1.6 s: the native 1 s stays.
        assert!(close(rules.cycle_duration(walk(), turn(100.0)), 1.0));
    }

    #[test]
    fn accelerating_shortens_the_cycle_down_to_half() {
        let rules = CycleRules::default();
        let accel = |a: f32| Motion {
            speed_mps: 1.4,
            acceleration_mps2: a,
            ..Default::default()
        };
        // 8 m/s²: 5 / 8 = 0.625 s.
        assert!(close(rules.cycle_duration(walk(), accel(8.0)), 0.625));
        // 20 m/s² would give 0.25 s: held at half of 1 s.
        assert!(close(rules.cycle_duration(walk(), accel(20.0)), 0.5));
        // 2 m/s² allows 2.5 s: no change.
        assert!(close(rules.cycle_duration(walk(), accel(2.0)), 1.0));
        // On a model half the size the limit halves: 2.5 / 4 = 0.625 s.
        let small = CycleRules::scaled(0.5);
        assert!(close(small.max_step_acceleration, 2.5));
        assert!(close(small.cycle_duration(walk(), accel(4.0)), 0.625));
    }

    #[test]
    fn rules_apply_in_order() {
        // Speed 1.12 stretches 1 s to 1.25 s; turning 150°/s caps it at
        // 160/150 = 1.0667 s; accelerating 6 m/s² gives 5/6 = 0.8333 s,
        // above half of 1.0667; the cap of 1.5 s does not bite.
        let m = Motion {
            speed_mps: 1.12,
            angular_speed_rad_s: 150f32.to_radians(),
            acceleration_mps2: 6.0,
        };
        let d = CycleRules::default().cycle_duration(walk(), m);
        assert!(close(d, 5.0 / 6.0), "{d}");
        let m = Motion::from_vectors(
            Vec3::new(0.0, 3.0, 1.12),
            Vec3::new(0.3, 150f32.to_radians(), 0.0),
            Vec3::new(6.0, -9.8, 0.0),
        );
        assert!(close(CycleRules::default().cycle_duration(walk(), m), d));
    }

    #[test]
    fn no_nan_out_of_bad_input() {
        let bad = [f32::NAN, f32::INFINITY, -1.0, 0.0, 1.0e-30, 1.0e30];
        for &x in &bad {
            for &y in &bad {
                let rules = CycleRules {
                    max_step_duration: x,
                    max_step_rotation_deg: y,
                    max_step_acceleration: x,
                };
                let native = NativeCycle {
                    frequency_hz: y,
                    speed_mps: x,
                };
                let m = Motion {
                    speed_mps: x,
                    angular_speed_rad_s: y,
                    acceleration_mps2: x,
                };
                let r = rules.run_cycle(native, m);
                assert!(
                    r.duration_s.is_finite() && r.duration_s > 0.0,
                    "{x} {y}: {r:?}"
                );
                assert!(r.distance_m.is_finite(), "{x} {y}: {r:?}");
            }
        }
    }
}
