//! Posing helpers for the generator: a pose that can answer model-space
//! questions while it is being built, and the analytic two-bone IK that
//! bends every leg.
//!
//! The generator mostly knows what it wants in character space (this foot
//! here, flat; that thigh pointing there), while clips store local
//! rotations. [`Poser`] bridges the two: a joint's model transform is
//! recomputed from its ancestors on demand, so a rotation can be set in
//! model space right after its parent changed, with no stale cache to
//! forget. Demo skeletons have under 30 joints, so walking the chain each
//! time costs nothing that matters.

use crate::{skeleton::JointIndex, Error, Skeleton, Transform};
use glam::{Mat3, Quat, Vec3};

/// Local transforms under construction, with model-space queries.
///
/// Scale is ignored: demo skeletons have unit scale everywhere.
pub(super) struct Poser<'a> {
    skeleton: &'a Skeleton,
    local: Vec<Transform>,
}

impl<'a> Poser<'a> {
    /// The rest pose.
    pub(super) fn new(skeleton: &'a Skeleton) -> Self {
        Self {
            skeleton,
            local: skeleton.joints().iter().map(|j| j.rest).collect(),
        }
    }

    /// Back to the rest pose.
    pub(super) fn reset(&mut self) {
        for (l, j) in self.local.iter_mut().zip(self.skeleton.joints()) {
            *l = j.rest;
        }
    }

    pub(super) fn skeleton(&self) -> &'a Skeleton {
        self.skeleton
    }

    pub(super) fn locals(&self) -> &[Transform] {
        &self.local
    }

    /// Local translation of `joint` (relative to its parent).
    pub(super) fn set_translation(&mut self, joint: JointIndex, t: Vec3) {
        self.local[joint as usize].translation = t;
    }

    /// Local rotation of `joint` (relative to its parent).
    pub(super) fn set_rotation(&mut self, joint: JointIndex, q: Quat) {
        self.local[joint as usize].rotation = q;
    }

    /// The rest local translation of `joint`.
    pub(super) fn rest_translation(&self, joint: JointIndex) -> Vec3 {
        self.skeleton.joint(joint).rest.translation
    }

    /// Model-space position and rotation of `joint` in the current pose.
    pub(super) fn model(&self, joint: JointIndex) -> (Vec3, Quat) {
        let own = &self.local[joint as usize];
        let (mut pos, mut rot) = (own.translation, own.rotation);
        let mut cur = joint;
        while let Some(p) = self.skeleton.parent(cur) {
            let parent = &self.local[p as usize];
            pos = parent.translation + parent.rotation * pos;
            rot = parent.rotation * rot;
            cur = p;
        }
        (pos, rot)
    }

    /// Model-space rotation of `joint`'s parent (identity for a root).
    pub(super) fn parent_rotation(&self, joint: JointIndex) -> Quat {
        self.skeleton
            .parent(joint)
            .map_or(Quat::IDENTITY, |p| self.model(p).1)
    }

    /// Sets `joint`'s local rotation so that its model-space rotation is `q`
    /// given the current pose of its ancestors.
    pub(super) fn set_model_rotation(&mut self, joint: JointIndex, q: Quat) {
        let local = (self.parent_rotation(joint).inverse() * q).normalize();
        self.local[joint as usize].rotation = local;
    }
}

/// Why a two-bone solve failed: the target is farther than the stretched
/// chain, nearer than the folded one, or on the pole axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Unreachable {
    pub distance: f32,
    pub min: f32,
    pub max: f32,
}

/// Relative margin kept from a fully stretched (or folded) chain: at the
/// limit the knee's position is ill-conditioned, and a target just past it
/// would silently not be met. The generator treats any such target as a
/// bug in its own proportions.
const REACH_MARGIN: f32 = 1e-4;

/// An analytic two-bone chain (thigh–shin, upper arm–forearm, femur–tibia):
/// given a target for `end` and a pole direction, the middle joint goes in
/// the plane of root, target and pole, on the pole's side.
#[derive(Clone, Debug)]
pub(super) struct TwoBone {
    upper: JointIndex,
    lower: JointIndex,
    upper_len: f32,
    lower_len: f32,
    /// Rest bone frames in model space, columns (bone direction,
    /// in-plane normal, bend-plane normal). A bone's new model rotation is
    /// the rotation taking its rest frame to its solved frame, applied on
    /// top of its rest model rotation; that keeps the bone's twist fixed
    /// relative to the bend plane, like a real hinge.
    rest_upper: Mat3,
    rest_lower: Mat3,
    rest_upper_rot: Quat,
    rest_lower_rot: Quat,
}

/// Frame of a bone: along the bone, in the bend plane, along the hinge.
fn bone_frame(dir: Vec3, hinge: Vec3) -> Mat3 {
    Mat3::from_cols(dir, hinge.cross(dir), hinge)
}

impl TwoBone {
    /// Reads the chain `upper → lower → end` from the rest pose `rest`.
    /// `rest_pole` gives the bend side when the rest chain is straight; a
    /// bent rest chain defines its own side.
    pub(super) fn new(
        rest: &Poser,
        upper: JointIndex,
        lower: JointIndex,
        end: JointIndex,
        rest_pole: Vec3,
    ) -> Result<Self, Error> {
        let sk = rest.skeleton();
        let name = |j: JointIndex| sk.joint(j).name.clone();
        if sk.parent(lower) != Some(upper) || sk.parent(end) != Some(lower) {
            return Err(Error::invalid(format!(
                "two-bone chain {} → {} → {} is not a parent–child chain",
                name(upper),
                name(lower),
                name(end)
            )));
        }
        let (p0, q0) = rest.model(upper);
        let (p1, q1) = rest.model(lower);
        let (p2, _) = rest.model(end);
        let (upper_len, lower_len) = ((p1 - p0).length(), (p2 - p1).length());
        let axis = (p2 - p0).normalize_or_zero();
        let bend = (p1 - p0) - axis * (p1 - p0).dot(axis);
        let side = if bend.length() > 1e-4 * upper_len {
            bend
        } else {
            rest_pole - axis * rest_pole.dot(axis)
        };
        let hinge = axis.cross(side).normalize_or_zero();
        if upper_len < 1e-4 || lower_len < 1e-4 || hinge == Vec3::ZERO {
            return Err(Error::invalid(format!(
                "two-bone chain {} → {} → {} is degenerate (zero-length bone or no bend plane)",
                name(upper),
                name(lower),
                name(end)
            )));
        }
        Ok(Self {
            upper,
            lower,
            upper_len,
            lower_len,
            rest_upper: bone_frame((p1 - p0) / upper_len, hinge),
            rest_lower: bone_frame((p2 - p1) / lower_len, hinge),
            rest_upper_rot: q0,
            rest_lower_rot: q1,
        })
    }

    /// Bends the chain so `end` lands exactly on `target`, the middle joint
    /// towards `pole` (character space). Sets the model rotations of
    /// `upper` and `lower` in `poser`; their ancestors must already be
    /// posed.
    pub(super) fn solve(
        &self,
        poser: &mut Poser,
        target: Vec3,
        pole: Vec3,
    ) -> Result<(), Unreachable> {
        let (l1, l2) = (self.upper_len, self.lower_len);
        let (root, _) = poser.model(self.upper);
        let to = target - root;
        let d = to.length();
        let (min, max) = (
            (l1 - l2).abs() * (1.0 + REACH_MARGIN) + 1e-6,
            (l1 + l2) * (1.0 - REACH_MARGIN),
        );
        let unreachable = Unreachable {
            distance: d,
            min,
            max,
        };
        if !(d >= min && d <= max) {
            return Err(unreachable);
        }
        let u = to / d;
        let v = (pole - u * pole.dot(u)).normalize_or_zero();
        if v == Vec3::ZERO {
            return Err(unreachable);
        }
        // Law of cosines for the angle at the root.
        let cos_a = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)).clamp(-1.0, 1.0);
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        let knee = root + l1 * (u * cos_a + v * sin_a);
        let hinge = u.cross(v);
        let upper_dir = (knee - root) / l1;
        let lower_dir = (target - knee).normalize();
        let upper_rot =
            Quat::from_mat3(&(bone_frame(upper_dir, hinge) * self.rest_upper.transpose()))
                * self.rest_upper_rot;
        let lower_rot =
            Quat::from_mat3(&(bone_frame(lower_dir, hinge) * self.rest_lower.transpose()))
                * self.rest_lower_rot;
        poser.set_model_rotation(self.upper, upper_rot.normalize());
        poser.set_model_rotation(self.lower, lower_rot.normalize());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Joint;

    fn leg(bent: bool) -> Skeleton {
        let j = |name: &str, parent: Option<JointIndex>, t: Vec3| Joint {
            name: name.into(),
            parent,
            rest: Transform::from_translation_rotation(t, Quat::IDENTITY),
        };
        let forward = if bent { 0.1 } else { 0.0 };
        Skeleton::new(vec![
            j("hips", None, Vec3::new(0.0, 1.0, 0.0)),
            j("thigh", Some(0), Vec3::new(0.1, -0.05, 0.0)),
            j("shin", Some(1), Vec3::new(0.0, -0.4, forward)),
            j("foot", Some(2), Vec3::new(0.0, -0.4, -forward)),
        ])
        .expect("valid test skeleton")
    }

    #[test]
    fn end_lands_on_target_with_knee_towards_pole() {
        for bent in [false, true] {
            let sk = leg(bent);
            let mut poser = Poser::new(&sk);
            let ik = TwoBone::new(&poser, 1, 2, 3, Vec3::Z).expect("chain");
            // Tilt the hips so the solve has a non-trivial parent.
            poser.set_rotation(0, Quat::from_rotation_y(0.3) * Quat::from_rotation_z(0.1));
            for target in [
                Vec3::new(0.1, 0.3, 0.3),
                Vec3::new(0.15, 0.3, -0.3),
                Vec3::new(0.0, 0.5, 0.1),
            ] {
                ik.solve(&mut poser, target, Vec3::Z).expect("reachable");
                let (end, _) = poser.model(3);
                assert!((end - target).length() < 1e-5, "{end} vs {target}");
                let (root, _) = poser.model(1);
                let (knee, _) = poser.model(2);
                // The knee is on the +Z side of the root–target line.
                let u = (target - root).normalize();
                let off = (knee - root) - u * (knee - root).dot(u);
                assert!(off.dot(Vec3::Z) > 0.0, "knee {knee} bends backwards");
                // Bone lengths are kept.
                let thigh = sk.joint(2).rest.translation.length();
                assert!(((knee - root).length() - thigh).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn rest_target_reproduces_rest_rotations() {
        let sk = leg(true);
        let mut poser = Poser::new(&sk);
        let ik = TwoBone::new(&poser, 1, 2, 3, Vec3::Z).expect("chain");
        let (target, _) = poser.model(3);
        ik.solve(&mut poser, target, Vec3::Z).expect("reachable");
        for j in [1, 2] {
            let q = poser.locals()[j].rotation;
            assert!(q.angle_between(Quat::IDENTITY) < 1e-3, "joint {j}: {q}");
        }
    }

    #[test]
    fn out_of_reach_is_an_error_not_a_clamp() {
        let sk = leg(false);
        let mut poser = Poser::new(&sk);
        let ik = TwoBone::new(&poser, 1, 2, 3, Vec3::Z).expect("chain");
        let err = ik
            .solve(&mut poser, Vec3::new(0.1, -0.2, 0.0), Vec3::Z)
            .expect_err("too far");
        assert!(err.distance > err.max);
        assert!(ik
            .solve(&mut poser, Vec3::new(0.1, 0.95, 0.0), Vec3::Z)
            .is_err());
    }

    #[test]
    fn set_model_rotation_inverts_the_parent() {
        let sk = leg(false);
        let mut poser = Poser::new(&sk);
        poser.set_rotation(0, Quat::from_rotation_x(0.4));
        let want = Quat::from_rotation_z(-0.7);
        poser.set_model_rotation(2, want);
        assert!(poser.model(2).1.angle_between(want) < 1e-5);
    }
}
