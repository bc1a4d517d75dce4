//! Built-in demo characters whose skeletons, clips and meshes are generated
//! entirely by our code, together with the ground truth the generator used.
//!
//! The truth is what makes these characters useful: leg detection and clip
//! analysis (SPEC §2) can be checked against the exact joints, markers,
//! speeds and contact instants the clips were built from, instead of against
//! eyeballed values from a hand-animated file.
//!
//! How a clip is made (see the submodules):
//! - `gait`: per leg, the foot's target path in character space: planted
//!   points slide backwards at exactly the gait speed, swings arc forward;
//!   every contact instant falls on a key.
//! - `solve`: analytic two-bone IK turns each foot target into joint
//!   rotations; `leg` wraps the per-leg chain (plantigrade limb,
//!   digitigrade limb or insect leg).
//! - `animate`: the frame loop that poses body and legs at every key and
//!   bakes LINEAR tracks, plus the [`GaitTruth`] of the clip.
//! - `biped`, `quadruped`, `hexapod`: the characters: skeleton,
//!   proportions, gait parameters and the upper-body motion.
//! - `mesh`: skinned boxes so a viewer can draw them; `rig`: skeleton
//!   building and assembly; `noise`: the seeded jitter.

mod animate;
mod biped;
mod gait;
mod hexapod;
mod leg;
mod mesh;
mod noise;
mod quadruped;
mod rig;
mod solve;
pub mod take;

use crate::{Error, Model};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The characters [`build`] knows, in a stable order.
pub const NAMES: &[&str] = &["biped", "quadruped", "hexapod"];

/// Largest accepted [`DemoOptions::jitter_m`]. Motion-capture noise is a
/// millimetre or two; 5 mm is already very noisy, and more could push a foot
/// target out of reach where a gait stretches a leg nearly straight.
pub const MAX_JITTER_M: f32 = 0.005;

/// Highest accepted key rate. Far above any capture rate in use; bounds the
/// size of the generated clips.
pub const MAX_FPS: f32 = 1000.0;

/// Lowest accepted key rate. Contact events sit on keys, so at low rates
/// rounding them moves strides and stances by a sizeable part of a key
/// (several centimetres); from 20 fps up the legs' reach allows for it.
pub const MIN_FPS: f32 = 20.0;

/// How to generate the clips.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemoOptions {
    /// Key rate of the generated clips (keys per second), in
    /// [[`MIN_FPS`], [`MAX_FPS`]]. Default 30.
    pub fps: f32,
    /// `false` (default): cycles are in place. `true`: the root joint's
    /// translation also carries the forward travel (`speed * t` along +Z),
    /// as motion capture does, so planted feet stand still.
    pub root_motion: bool,
    /// Fraction of the cycle by which every clip's start is shifted
    /// (rounded to a whole key). 0.5 on the biped starts on the other foot.
    pub phase_shift: f32,
    /// Uniform noise of ± this many metres per axis on every foot target
    /// before IK, like motion capture. Deterministic from `seed`.
    pub jitter_m: f32,
    /// Seed of the jitter noise.
    pub seed: u64,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            fps: 30.0,
            root_motion: false,
            phase_shift: 0.0,
            jitter_m: 0.0,
            seed: 0,
        }
    }
}

impl DemoOptions {
    /// Checks every field; each error names the field and the valid range.
    pub fn validate(&self) -> Result<(), Error> {
        if !(MIN_FPS..=MAX_FPS).contains(&self.fps) {
            return Err(Error::invalid(format!(
                "demo option fps is {}; it must be a number in [{MIN_FPS}, {MAX_FPS}]",
                self.fps
            )));
        }
        if !self.phase_shift.is_finite() {
            return Err(Error::invalid(format!(
                "demo option phase_shift is {}; it must be finite",
                self.phase_shift
            )));
        }
        if !self.jitter_m.is_finite() || self.jitter_m < 0.0 || self.jitter_m > MAX_JITTER_M {
            return Err(Error::invalid(format!(
                "demo option jitter_m is {}; it must be a finite number in [0, {MAX_JITTER_M}] m",
                self.jitter_m
            )));
        }
        Ok(())
    }
}

/// A generated character and the truth its clips were built from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Demo {
    pub model: Model,
    /// The legs, in a fixed order that [`GaitTruth::legs`] follows.
    pub legs: Vec<LegTruth>,
    /// One per clip of `model`, same order.
    pub gaits: Vec<GaitTruth>,
}

/// One leg as the generator built it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegTruth {
    /// E.g. "left", "hind_left", "mid_right".
    pub name: String,
    /// Joint where the leg leaves the body.
    pub hip: String,
    /// Joint that rotates the foot: the foot joint on the biped, the paw
    /// joint (below the hock or wrist) on the dog, the tip on the hexapod.
    pub ankle: String,
    /// Toe joint; equals `ankle` for point feet.
    pub toe: String,
    /// Heel marker in the ankle joint's space.
    pub heel_offset: Vec3,
    /// Toe-tip marker in the toe joint's space.
    pub toe_tip_offset: Vec3,
    /// Heel-to-toe-tip length on the ground; for point feet, the pad size.
    pub foot_length: f32,
    pub foot_width: f32,
}

/// What kind of clip a [`GaitTruth`] describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GaitKind {
    /// A walk or run loop.
    Cycle,
    /// Standing (idle): every foot stays planted.
    Grounded,
}

/// The truth of one clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaitTruth {
    pub clip: String,
    pub kind: GaitKind,
    /// Loop length: a whole number of keys at the requested fps.
    pub duration_s: f32,
    /// Speed of the planted feet over the ground; zero when grounded.
    pub speed_mps: f32,
    /// Unit travel direction in character space (+Z); zero when grounded.
    pub direction: Vec3,
    /// Per leg, same order as [`Demo::legs`]; empty when grounded.
    pub legs: Vec<LegTiming>,
}

/// When a foot touches down and leaves, as fractions of the clip duration
/// in `[0, 1)`. Every instant is a key time of the clip. For point feet the
/// heel and toe values are equal.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegTiming {
    pub heel_strike: f32,
    pub toe_strike: f32,
    pub heel_lift: f32,
    pub toe_lift: f32,
}

/// Builds the demo character `name` (one of [`NAMES`]).
///
/// Fails with [`Error::Invalid`] on an unknown name (the message lists the
/// valid ones) or on invalid options (see [`DemoOptions::validate`]).
pub fn build(name: &str, options: &DemoOptions) -> Result<Demo, Error> {
    let make: fn(&DemoOptions) -> Result<Demo, Error> = match name {
        "biped" => biped::build,
        "quadruped" => quadruped::build,
        "hexapod" => hexapod::build,
        _ => {
            return Err(Error::invalid(format!(
                "unknown demo character '{name}'; valid names are: {}",
                NAMES.join(", ")
            )))
        }
    };
    options.validate()?;
    make(options)
}

impl Demo {
    /// The legs exactly as the generator built them, as a [`Rig`](crate::Rig): what
    /// detection should find, and what the analysis is tested with so that
    /// its accuracy is measured alone.
    pub fn truth_rig(&self) -> Result<crate::Rig, Error> {
        let sk = &self.model.skeleton;
        let find = |n: &str| {
            sk.find(n).ok_or_else(|| {
                Error::Invalid(format!("truth names joint '{n}', which the skeleton lacks"))
            })
        };
        let legs = self
            .legs
            .iter()
            .map(|l| {
                let (hip, ankle) = (find(&l.hip)?, find(&l.ankle)?);
                Ok(crate::Leg {
                    name: l.name.clone(),
                    hip,
                    chain: sk.chain(hip, ankle).ok_or_else(|| {
                        Error::Invalid(format!("leg '{}': ankle is not below the hip", l.name))
                    })?,
                    chain_tip: ankle,
                    ankle,
                    toe: find(&l.toe)?,
                    heel_offset: l.heel_offset,
                    toe_tip_offset: l.toe_tip_offset,
                    foot_length: l.foot_length,
                    foot_width: l.foot_width,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        Ok(crate::Rig {
            legs,
            ground_height: 0.0,
            groups: Vec::new(),
        })
    }
}
