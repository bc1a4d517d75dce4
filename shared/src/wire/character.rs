//! One character's state in floats: what the server captures from a
//! solved [`Character`] and what the viewer gets back after decoding.

use crate::{
    footstep::Footprint,
    solver::{Character, LegPhase},
    Pose,
};
use glam::{Quat, Vec3};

/// A footprint as the wire carries it (world space): the heel and toe
/// ends on the ground and the ground normal. Its orientation is not sent;
/// it is the frame with +Y along `normal` and +Z from heel to toe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootprintState {
    pub heel: Vec3,
    pub toe: Vec3,
    pub normal: Vec3,
}

impl FootprintState {
    pub const ZERO: Self = Self {
        heel: Vec3::ZERO,
        toe: Vec3::ZERO,
        normal: Vec3::Y,
    };
}

impl From<&Footprint> for FootprintState {
    fn from(f: &Footprint) -> Self {
        Self {
            heel: f.heel,
            toe: f.toe,
            normal: f.normal,
        }
    }
}

/// What a client needs of one leg to predict it between frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegState {
    pub phase: LegPhase,
    /// Leg cycle time from stance, `[0, 1)`.
    pub cycle: f32,
    /// The footprint the foot stands on (or last stood on).
    pub footprint: FootprintState,
    /// Where the foot is going (the predicted next footprint in flight;
    /// the footprint itself while planted).
    pub next: FootprintState,
}

impl LegState {
    pub const REST: Self = Self {
        phase: LegPhase::Planted,
        cycle: 0.0,
        footprint: FootprintState::ZERO,
        next: FootprintState::ZERO,
    };
}

/// One character's state in floats.
#[derive(Clone, Debug, PartialEq)]
pub struct CharacterFrame {
    /// Where the model's origin is placed (world), and its orientation
    /// (character space → world): `Character::root_position` and
    /// `root_orientation`.
    pub root_position: Vec3,
    pub root_orientation: Quat,
    /// Local rotation and translation of every joint (`Character::pose`);
    /// scales are not carried: a viewer keeps the rest scales.
    pub rotations: Vec<Quat>,
    pub translations: Vec<Vec3>,
    /// Shared normalised cycle time, `[0, 1)`, and the cycle's length in
    /// seconds: `phase` advances by `dt / cycle_duration`.
    pub phase: f32,
    pub cycle_duration: f32,
    /// Blend weight per motion of `Locomotion::motions`.
    pub weights: Vec<f32>,
    pub legs: Vec<LegState>,
}

impl Default for CharacterFrame {
    fn default() -> Self {
        Self {
            root_position: Vec3::ZERO,
            root_orientation: Quat::IDENTITY,
            rotations: Vec::new(),
            translations: Vec::new(),
            phase: 0.0,
            cycle_duration: 1.0,
            weights: Vec::new(),
            legs: Vec::new(),
        }
    }
}

impl CharacterFrame {
    /// The state of `ch` after its last tick. (Everything is read from
    /// the character, whose buffers were sized from its `Locomotion`, so
    /// no `Locomotion` is needed here.)
    pub fn capture(ch: &Character) -> Self {
        let mut f = Self::default();
        f.capture_into(ch);
        f
    }

    /// [`CharacterFrame::capture`] into `self`, reusing its buffers: no
    /// allocation once they have the character's sizes.
    pub fn capture_into(&mut self, ch: &Character) {
        self.root_position = ch.root_position;
        self.root_orientation = ch.root_orientation;
        self.rotations.clear();
        self.rotations
            .extend(ch.pose.locals().iter().map(|t| t.rotation));
        self.translations.clear();
        self.translations
            .extend(ch.pose.locals().iter().map(|t| t.translation));
        self.phase = ch.phase;
        self.cycle_duration = ch.cycle_duration;
        self.weights.clear();
        self.weights.extend_from_slice(&ch.weights);
        self.legs.clear();
        self.legs.extend(ch.legs.iter().map(|l| LegState {
            phase: l.phase,
            cycle: l.cycle,
            footprint: (&l.footprint).into(),
            next: (&l.next).into(),
        }));
    }

    /// Writes the joint rotations and translations into `pose` (scales
    /// are left as they are: set the rest pose once). Joints beyond the
    /// shorter of the two are left alone.
    pub fn write_pose(&self, pose: &mut Pose) {
        for ((t, &r), &p) in pose
            .locals_mut()
            .iter_mut()
            .zip(&self.rotations)
            .zip(&self.translations)
        {
            t.rotation = r;
            t.translation = p;
        }
    }
}
