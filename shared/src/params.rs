//! The run-time parameters of SPEC 4.8, with the original product's
//! defaults. Those were tuned for a human-sized character (legs ≈ 0.9 m),
//! so [`Params::scaled_for`] scales every distance and acceleration by the
//! model's leg length: the same defaults then suit a hexapod 25 cm tall
//! and a fox modelled in centimetres. Users fill the struct from JSON;
//! every field has its default, unknown fields are errors.

use crate::Error;
use serde::{Deserialize, Serialize};

/// Leg length the defaults were tuned for, metres.
pub const REFERENCE_LEG_LENGTH: f32 = 0.9;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Most the IK may turn a foot from its animated orientation, degrees.
    pub max_foot_rotation_deg: f32,
    /// Most the IK may move an ankle from its animated position, metres.
    pub max_ik_adjustment: f32,
    /// Steps shorter than this keep the foot parked, metres.
    pub min_step_distance: f32,
    /// A cycle never lasts longer, seconds.
    pub max_step_duration: f32,
    /// Most the character may turn in one step, degrees.
    pub max_step_rotation_deg: f32,
    /// Most the speed may change within one step, m/s².
    pub max_step_acceleration: f32,
    /// Never step higher (or lower) than this, metres.
    pub max_step_height: f32,
    /// Ground steeper than this is not stood on, degrees.
    pub max_slope_deg: f32,
    /// Time constant of blend-weight smoothing, seconds.
    pub blend_smoothing: f32,
    /// How much the body's X axis (roll) follows the ground under the feet
    /// (0–1). Unset: by the number of legs, as SPEC 4.7 recommends (see
    /// [`Params::ground_hug_for`]).
    pub ground_hug_x: Option<f32>,
    /// How much the body's Z axis (pitch) follows the ground under the
    /// feet (0–1). Unset: by the number of legs.
    pub ground_hug_z: Option<f32>,
    /// Lean into climbs (0–1) and how quickly it reacts.
    pub climb_tilt: f32,
    pub climb_tilt_sensitivity: f32,
    /// Lean with acceleration and how quickly it reacts.
    pub accelerate_tilt: f32,
    pub accelerate_tilt_sensitivity: f32,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            max_foot_rotation_deg: 45.0,
            max_ik_adjustment: 0.5,
            min_step_distance: 0.2,
            max_step_duration: 1.5,
            max_step_rotation_deg: 160.0,
            max_step_acceleration: 5.0,
            max_step_height: 1.0,
            max_slope_deg: 60.0,
            blend_smoothing: 0.2,
            ground_hug_x: None,
            ground_hug_z: None,
            climb_tilt: 0.5,
            climb_tilt_sensitivity: 0.0,
            accelerate_tilt: 0.02,
            accelerate_tilt_sensitivity: 0.0,
        }
    }
}

impl Params {
    /// Reads parameters from JSON (missing fields keep their defaults) and
    /// validates them.
    pub fn from_json(text: &str) -> Result<Self, Error> {
        let p: Params =
            serde_json::from_str(text).map_err(|e| Error::Invalid(format!("parameters: {e}")))?;
        p.validate()?;
        Ok(p)
    }

    /// Every value finite and in its range.
    pub fn validate(&self) -> Result<(), Error> {
        let checks: [(&str, f32, f32, f32); 15] = [
            (
                "max_foot_rotation_deg",
                self.max_foot_rotation_deg,
                0.0,
                180.0,
            ),
            ("max_ik_adjustment", self.max_ik_adjustment, 0.0, f32::MAX),
            ("min_step_distance", self.min_step_distance, 0.0, f32::MAX),
            ("max_step_duration", self.max_step_duration, 1e-3, f32::MAX),
            (
                "max_step_rotation_deg",
                self.max_step_rotation_deg,
                0.0,
                360.0,
            ),
            (
                "max_step_acceleration",
                self.max_step_acceleration,
                0.0,
                f32::MAX,
            ),
            ("max_step_height", self.max_step_height, 0.0, f32::MAX),
            ("max_slope_deg", self.max_slope_deg, 0.0, 90.0),
            ("blend_smoothing", self.blend_smoothing, 0.0, f32::MAX),
            ("ground_hug_x", self.ground_hug_x.unwrap_or(0.0), 0.0, 1.0),
            ("ground_hug_z", self.ground_hug_z.unwrap_or(0.0), 0.0, 1.0),
            ("climb_tilt", self.climb_tilt, 0.0, 1.0),
            (
                "climb_tilt_sensitivity",
                self.climb_tilt_sensitivity,
                0.0,
                f32::MAX,
            ),
            ("accelerate_tilt", self.accelerate_tilt, 0.0, f32::MAX),
            (
                "accelerate_tilt_sensitivity",
                self.accelerate_tilt_sensitivity,
                0.0,
                f32::MAX,
            ),
        ];
        for (name, v, lo, hi) in checks {
            if !v.is_finite() || v < lo || v > hi {
                return Err(Error::Invalid(format!(
                    "parameter {name} = {v} is outside [{lo}, {}]",
                    if hi == f32::MAX {
                        "∞".to_string()
                    } else {
                        hi.to_string()
                    }
                )));
            }
        }
        Ok(())
    }

    /// These parameters for a model whose legs are `leg_length` long:
    /// distances and accelerations scale with it; angles, times and
    /// fractions do not.
    /// Ground hugging (X, Z) for a character with `legs` legs: what is
    /// set, else SPEC 4.7's recommendation: none for one or two legs, Z
    /// (pitch) for three to five, both for six or more.
    pub fn ground_hug_for(&self, legs: usize) -> (f32, f32) {
        let (x, z) = match legs {
            0..=2 => (0.0, 0.0),
            3..=5 => (0.0, 1.0),
            _ => (1.0, 1.0),
        };
        (
            self.ground_hug_x.unwrap_or(x),
            self.ground_hug_z.unwrap_or(z),
        )
    }

    pub fn scaled_for(&self, leg_length: f32) -> Self {
        let k = if leg_length.is_finite() && leg_length > 0.0 {
            leg_length / REFERENCE_LEG_LENGTH
        } else {
            1.0
        };
        Self {
            max_ik_adjustment: self.max_ik_adjustment * k,
            min_step_distance: self.min_step_distance * k,
            max_step_acceleration: self.max_step_acceleration * k,
            max_step_height: self.max_step_height * k,
            // Radians per unit of acceleration: accelerations grow with the
            // model, so the lean per unit shrinks (the same lean for the
            // same motion relative to the body).
            accelerate_tilt: self.accelerate_tilt / k,
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_originals() {
        let p = Params::default();
        assert_eq!(p.max_foot_rotation_deg, 45.0);
        assert_eq!(p.max_ik_adjustment, 0.5);
        assert_eq!(p.min_step_distance, 0.2);
        assert_eq!(p.max_step_duration, 1.5);
        assert_eq!(p.max_step_rotation_deg, 160.0);
        assert_eq!(p.max_step_acceleration, 5.0);
        assert_eq!(p.max_step_height, 1.0);
        assert_eq!(p.max_slope_deg, 60.0);
        assert_eq!(p.blend_smoothing, 0.2);
        assert_eq!((p.ground_hug_x, p.ground_hug_z), (None, None));
        // SPEC 4.7: bipeds upright, four legs pitch with the ground,
        // spiders and crabs both; what a user sets wins.
        assert_eq!(p.ground_hug_for(2), (0.0, 0.0));
        assert_eq!(p.ground_hug_for(4), (0.0, 1.0));
        assert_eq!(p.ground_hug_for(8), (1.0, 1.0));
        let set = Params {
            ground_hug_z: Some(0.25),
            ..Params::default()
        };
        assert_eq!(set.ground_hug_for(4), (0.0, 0.25));
        assert_eq!((p.climb_tilt, p.climb_tilt_sensitivity), (0.5, 0.0));
        assert_eq!(
            (p.accelerate_tilt, p.accelerate_tilt_sensitivity),
            (0.02, 0.0)
        );
        p.validate().unwrap();
    }

    #[test]
    fn json_fills_what_it_names() {
        let p = Params::from_json(r#"{"ground_hug_z": 1.0, "max_step_height": 0.4}"#).unwrap();
        assert_eq!(p.ground_hug_z, Some(1.0));
        assert_eq!(p.ground_hug_x, None);
        assert_eq!(p.max_step_height, 0.4);
        assert_eq!(p.max_slope_deg, 60.0);
        assert!(Params::from_json(r#"{"max_step_hieght": 0.4}"#)
            .unwrap_err()
            .to_string()
            .contains("max_step_hieght"));
        assert!(Params::from_json(r#"{"ground_hug_x": 2.0}"#)
            .unwrap_err()
            .to_string()
            .contains("ground_hug_x"));
        assert!(Params::from_json(r#"{"max_slope_deg": -1}"#).is_err());
        assert!(Params::from_json("not json").is_err());
    }

    #[test]
    fn distances_scale_with_the_legs_angles_do_not() {
        let p = Params::default().scaled_for(0.45);
        assert!((p.max_ik_adjustment - 0.25).abs() < 1e-6);
        assert!((p.min_step_distance - 0.1).abs() < 1e-6);
        assert!((p.max_step_height - 0.5).abs() < 1e-6);
        assert!((p.max_step_acceleration - 2.5).abs() < 1e-6);
        assert_eq!(p.max_slope_deg, 60.0);
        assert_eq!(p.max_step_duration, 1.5);
        assert_eq!(Params::default().scaled_for(f32::NAN), Params::default());
    }
}
