//! Legs: which joints make each leg, where its heel and toe tip are, how
//! big its foot is (SPEC §1), found automatically ([`detect`]) or read
//! from a rig file ([`RigFile`]) that overrides detection.

pub mod detect;
mod file;
pub mod markers;
pub mod side_words;

pub use file::{LegSpec, RigFile};

use crate::skeleton::JointIndex;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// One leg of a character.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Leg {
    /// `left`, `right`, `front_left`, … (see [`detect`] for the scheme).
    pub name: String,
    /// The joint where the leg leaves the body (thigh, upper arm, coxa).
    pub hip: JointIndex,
    /// The joints IK bends, from `hip` down to `chain_tip`, parents first,
    /// then, when the chain's last bone has no joint at its far end (the
    /// shin is the rig's last leg bone and carries a separate foot), the
    /// ankle itself: the IK target is the last entry's origin. At least
    /// three: two segments between hip and ankle.
    pub chain: Vec<JointIndex>,
    /// The last joint of the leg's own limb in `chain`. It is `ankle`
    /// itself for ordinary legs; rigs that drive the foot as a separate
    /// effector (the feet hang off the armature root) end it at the joint
    /// that carries the foot: the shin's tip,
    /// whose origin meets the ankle, or the shin itself when no joint marks
    /// its tip (the ankle then ends `chain`).
    pub chain_tip: JointIndex,
    /// The joint that rotates the foot (low on the leg for digitigrades).
    pub ankle: JointIndex,
    /// The joint that bends the toes, or `ankle` again for point feet.
    pub toe: JointIndex,
    /// Heel marker, in the ankle joint's space.
    pub heel_offset: Vec3,
    /// Toe-tip marker, in the toe joint's space.
    pub toe_tip_offset: Vec3,
    /// Heel to toe tip, metres.
    pub foot_length: f32,
    /// Across the sole, metres.
    pub foot_width: f32,
}

impl Leg {
    /// True when the foot is not a child of the chain (IK must place the
    /// foot joint itself as well as bend the chain).
    pub fn separate_foot(&self) -> bool {
        self.chain_tip != self.ankle
    }
}

/// All legs of a character, and the floor height of its clips.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rig {
    pub legs: Vec<Leg>,
    /// Height of the floor the clips were animated on (SPEC §0), metres.
    pub ground_height: f32,
    /// The clips' motion groups (SPEC 1), by clip name; none: one group
    /// of every cycle and the first grounded clip.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub groups: Vec<crate::blend::GroupSpec>,
}

impl Rig {
    /// Mean length of the legs along their chains, with each joint where
    /// `at` puts it (a pose's model space): the character's size.
    pub fn mean_leg_length(&self, at: impl Fn(JointIndex) -> Vec3) -> f32 {
        let total: f32 = self
            .legs
            .iter()
            .map(|l| {
                l.chain
                    .windows(2)
                    .map(|w| at(w[0]).distance(at(w[1])))
                    .sum::<f32>()
            })
            .sum();
        total / self.legs.len().max(1) as f32
    }
}
