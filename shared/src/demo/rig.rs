//! Building a demo skeleton joint by joint, and assembling the finished
//! [`Demo`] from its parts.
//!
//! Demo skeletons use identity rest rotations: each joint's rest
//! translation alone places it, so in the rest pose every joint's space has
//! the character's axes (+Y up, +Z forward) and offsets read like
//! measurements.

use super::animate::Generated;
use super::leg::LegRig;
use super::solve::Poser;
use super::{mesh, Demo};
use crate::{skeleton::JointIndex, Error, Joint, Material, Mesh, Model, Skeleton, Transform};
use glam::Vec3;

/// Left (+X, the character's left when it faces +Z) or right.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Side {
    Left,
    Right,
}

impl Side {
    pub(super) const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// +1 on the left, −1 on the right: multiplies X offsets and the
    /// angles that mirror across the YZ plane.
    pub(super) fn sign(self) -> f32 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// Joint-name suffix.
    pub(super) fn suffix(self) -> &'static str {
        match self {
            Side::Left => "l",
            Side::Right => "r",
        }
    }

    /// Leg-name word.
    pub(super) fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// Mirrors a left-side offset to this side.
    pub(super) fn mirror(self, v: Vec3) -> Vec3 {
        Vec3::new(v.x * self.sign(), v.y, v.z)
    }
}

/// Joints in the order they are added; the first is the root.
pub(super) struct RigBuilder {
    joints: Vec<Joint>,
}

impl RigBuilder {
    /// A skeleton whose root joint, `root`, sits at the origin.
    pub(super) fn new(root: &str) -> Self {
        Self {
            joints: vec![Joint {
                name: root.into(),
                parent: None,
                rest: Transform::IDENTITY,
            }],
        }
    }

    /// Adds a joint at `offset` from `parent` and returns its index.
    pub(super) fn add(
        &mut self,
        name: impl Into<String>,
        parent: JointIndex,
        offset: Vec3,
    ) -> JointIndex {
        self.joints.push(Joint {
            name: name.into(),
            parent: Some(parent),
            rest: Transform::from_translation_rotation(offset, glam::Quat::IDENTITY),
        });
        // Demo skeletons have a few dozen joints; `Skeleton::new` checks
        // the count anyway.
        (self.joints.len() - 1) as JointIndex
    }

    pub(super) fn build(self) -> Result<Skeleton, Error> {
        Skeleton::new(self.joints)
    }
}

/// A character's generated parts.
pub(super) struct Parts<'a> {
    pub skeleton: &'a Skeleton,
    pub legs: &'a [LegRig],
    pub clips: Vec<Generated>,
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
}

/// The finished [`Demo`]: model with one skin over every joint, truth.
pub(super) fn assemble(parts: Parts) -> Demo {
    let rest = Poser::new(parts.skeleton);
    let (clips, gaits) = parts.clips.into_iter().map(|g| (g.clip, g.truth)).unzip();
    Demo {
        model: Model {
            skeleton: parts.skeleton.clone(),
            clips,
            skins: vec![mesh::skin(parts.skeleton)],
            meshes: parts.meshes,
            materials: parts.materials,
            images: Vec::new(),
            warnings: Vec::new(),
        },
        legs: parts.legs.iter().map(|l| l.truth(&rest)).collect(),
        gaits,
    }
}
