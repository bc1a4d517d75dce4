//! A pose: one local transform per joint, and the pass that turns local
//! transforms into model (character) space.

use crate::{Skeleton, Transform};
use glam::Affine3A;

/// Local joint transforms, indexed like the skeleton's joints. Owned by the
/// caller and reused across frames: sampling and blending write into it.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    local: Vec<Transform>,
}

impl Pose {
    pub fn from_locals(local: Vec<Transform>) -> Self {
        Self { local }
    }

    pub fn len(&self) -> usize {
        self.local.len()
    }

    pub fn is_empty(&self) -> bool {
        self.local.is_empty()
    }

    pub fn locals(&self) -> &[Transform] {
        &self.local
    }

    pub fn locals_mut(&mut self) -> &mut [Transform] {
        &mut self.local
    }

    /// Overwrites this pose with the skeleton's rest pose (no allocation
    /// when the sizes already match).
    pub fn set_rest(&mut self, skeleton: &Skeleton) {
        self.local.clear();
        self.local.extend(skeleton.joints().iter().map(|j| j.rest));
    }
}

impl std::ops::Index<usize> for Pose {
    type Output = Transform;
    fn index(&self, i: usize) -> &Transform {
        &self.local[i]
    }
}

impl std::ops::IndexMut<usize> for Pose {
    fn index_mut(&mut self, i: usize) -> &mut Transform {
        &mut self.local[i]
    }
}

/// Model-space transform of every joint: `model[i] = model[parent] * local[i]`.
///
/// One forward pass, no allocation: the skeleton guarantees parents come
/// first, so each parent is final before its children read it.
///
/// # Panics
/// If `local` or `out` are shorter than the skeleton (a caller bug, not a
/// data error: buffers are sized from the same skeleton).
pub fn model_space(skeleton: &Skeleton, local: &[Transform], out: &mut [Affine3A]) {
    let n = skeleton.len();
    let (local, out) = (&local[..n], &mut out[..n]);
    for (i, joint) in skeleton.joints().iter().enumerate() {
        let m = local[i].to_affine();
        out[i] = match joint.parent {
            Some(p) => out[p as usize] * m,
            None => m,
        };
    }
}

/// A reusable buffer of model-space matrices for one skeleton.
#[derive(Clone, Debug, Default)]
pub struct ModelSpace {
    matrices: Vec<Affine3A>,
}

impl ModelSpace {
    pub fn new(skeleton: &Skeleton) -> Self {
        Self {
            matrices: vec![Affine3A::IDENTITY; skeleton.len()],
        }
    }

    /// Recomputes from a pose. Allocation-free once sized.
    pub fn compute(&mut self, skeleton: &Skeleton, pose: &Pose) {
        self.matrices.resize(skeleton.len(), Affine3A::IDENTITY);
        model_space(skeleton, pose.locals(), &mut self.matrices);
    }

    pub fn matrices(&self) -> &[Affine3A] {
        &self.matrices
    }

    /// Copies `other`'s matrices in (same skeleton: no allocation).
    pub fn copy_from(&mut self, other: &ModelSpace) {
        self.matrices.clone_from(&other.matrices);
    }

    pub fn get(&self, i: usize) -> &Affine3A {
        &self.matrices[i]
    }

    /// Joint `i`'s matrix, to change in place (the solver repairs a clip's
    /// pose in model space before solving from it).
    pub(crate) fn get_mut(&mut self, i: usize) -> &mut Affine3A {
        &mut self.matrices[i]
    }
}
