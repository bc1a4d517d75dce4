//! Heel and toe-tip markers and foot size, measured from the geometry
//! (SPEC §1): the original product asked the user to type these; we read
//! them off the mesh, or off the joints when there is no mesh.
//!
//! # The rule
//!
//! At a reference pose where the foot stands flat (see
//! [`detect`](super::detect) for how it is picked):
//!
//! - **Foot vertices**: skinned vertices whose dominant weight is on a foot
//!   joint (the ankle or any joint below it), and the vertices of rigid
//!   meshes ([`Attachment::Joint`]) attached to a foot joint, in model
//!   space. Skinning is linear blend skinning:
//!   `Σ wᵢ · (model[jointᵢ] · inverse_bindᵢ) · v`; rigid meshes are
//!   `model[joint] · v`.
//! - **Sole**: the foot vertices within [`SOLE_BAND`] × (the foot's
//!   horizontal extent) of the lowest one, so a slightly tilted or curved
//!   sole still counts whole.
//! - **Forward**: the horizontal direction from the ankle to the toe's end
//!   (the toe's deepest descendant, e.g. a BVH End Site, else the toe);
//!   +Z when that is too short to give a direction.
//! - **Heel** = the rear end of the sole, **toe tip** = its front end: the
//!   extreme along forward, across at the mean of the sole vertices in the
//!   last [`END_SLICE`] of the length, both at the sole's bottom height.
//!   Length = horizontal heel→tip distance; width = the sole's extent
//!   across.
//! - **Point feet**: a foot with a single joint (toe = ankle) whose sole is
//!   shorter than [`POINT_FOOT`] × the leg's length (an insect's tarsus pad)
//!   is a point contact: both markers at the sole's centre. A heel–toe roll
//!   measured across a pad that small would be noise.
//! - **No mesh** (motion capture): heel = the ankle projected onto the
//!   ground, toe tip = the toe's end projected onto the ground; width =
//!   [`WIDTH_FROM_LENGTH`] × length. With nothing below the ankle it is a
//!   point foot of [`POINT_PAD`] × the leg's length.
//!
//! Offsets are stored in the ankle's (heel) and toe's (toe tip) joint
//! space, as [`Leg`](super::Leg) expects.

use crate::{model::Attachment, skeleton::JointIndex, Error, Model, Skeleton};
use glam::{Affine3A, Mat4, Vec3};

/// Height of the sole band above the lowest foot vertex, as a fraction of
/// the foot's horizontal extent along forward (a 26 cm human foot: 2.6 cm,
/// enough for a 5° tilt of the reference pose or a rounded heel).
pub const SOLE_BAND: f32 = 0.1;

/// Fraction of the sole's length at each end whose vertices give the
/// heel's and the toe tip's position across the foot.
pub const END_SLICE: f32 = 0.1;

/// A one-joint foot shorter than this fraction of the leg is a point foot.
/// The built-in hexapod's pad is 8 % of its leg; feet that roll are
/// longer: Fox's paws are 12.5 % (hind) and 19 % (front) of their legs, a
/// human foot ~27 %.
pub const POINT_FOOT: f32 = 0.1;

/// Foot width as a fraction of its length when there is no mesh to measure
/// it (an adult human foot is about 0.38 as wide as it is long).
pub const WIDTH_FROM_LENGTH: f32 = 0.4;

/// Size of a point foot with no mesh, as a fraction of the leg's length
/// (the built-in hexapod's pad is 8 % of its leg).
pub const POINT_PAD: f32 = 0.08;

/// Most joints below an ankle that count as its foot when the reference
/// pose is chosen or a separate foot is tracked (a foot with all its toe
/// bones has well under this many; it bounds the work on hostile rigs).
pub const MAX_FOOT_JOINTS: usize = 32;

/// Where a foot's markers are and how big it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootMarkers {
    /// Heel marker in the ankle joint's space.
    pub heel_offset: Vec3,
    /// Toe-tip marker in the toe joint's space.
    pub toe_tip_offset: Vec3,
    /// Horizontal heel → toe-tip distance (point feet: the pad's length).
    pub foot_length: f32,
    /// Across the sole.
    pub foot_width: f32,
}

/// The joints a foot is measured from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootJoints {
    pub ankle: JointIndex,
    /// The ankle again for a one-joint foot.
    pub toe: JointIndex,
    /// Sum of the leg chain's segment lengths; scales the point-foot rule
    /// and the sizes used when nothing can be measured.
    pub leg_length: f32,
}

/// Measures a foot at one pose.
///
/// `matrices` are the model-space joint transforms of the reference pose
/// (one per skeleton joint); `ground` is the floor height, used only when
/// there is no foot geometry and markers are projected from the joints.
///
/// Fails with [`Error::Invalid`] when `matrices` does not cover the
/// skeleton, a joint index is out of range, or the ankle or toe transform
/// cannot be inverted (a zero scale), so an offset cannot be expressed.
pub fn measure(
    model: &Model,
    matrices: &[Affine3A],
    foot: FootJoints,
    ground: f32,
) -> Result<FootMarkers, Error> {
    let sk = &model.skeleton;
    let n = sk.len();
    if matrices.len() < n || foot.ankle as usize >= n || foot.toe as usize >= n {
        return Err(Error::invalid(
            "foot markers: joint index or pose outside the skeleton",
        ));
    }
    if !foot.leg_length.is_finite() || foot.leg_length <= 0.0 {
        return Err(Error::invalid(format!(
            "foot markers for '{}': the leg has no length",
            sk.joint(foot.ankle).name
        )));
    }
    let in_foot = subtree(sk, foot.ankle);
    let mut vertices = Vec::new();
    let mut skinning = Skinning::new(model);
    skinning.update(model, matrices);
    skinning.for_each_vertex(model, matrices, |joint, p| {
        if in_foot.get(joint as usize).copied().unwrap_or(false) {
            vertices.push(p);
        }
    });
    let ankle_pos = Vec3::from(matrices[foot.ankle as usize].translation);
    let end = Vec3::from(matrices[toe_end(sk, foot.toe) as usize].translation);
    let forward = horizontal_direction(end - ankle_pos, 0.01 * foot.leg_length);
    let (heel, tip, length, width) = if vertices.is_empty() {
        from_joints(ankle_pos, end, ground, foot.leg_length)
    } else {
        from_sole(&vertices, forward, foot)
    };
    let heel_offset = to_joint_space(&matrices[foot.ankle as usize], heel);
    let toe_tip_offset = to_joint_space(&matrices[foot.toe as usize], tip);
    let measured = FootMarkers {
        heel_offset,
        toe_tip_offset,
        foot_length: length,
        foot_width: width,
    };
    if !(heel_offset.is_finite()
        && toe_tip_offset.is_finite()
        && length.is_finite()
        && width.is_finite())
    {
        return Err(Error::invalid(format!(
            "foot markers for '{}': the ankle or toe joint has a degenerate (zero-scale) transform at the reference pose",
            sk.joint(foot.ankle).name
        )));
    }
    Ok(measured)
}

/// `root` and every joint below it (parents precede children, so one
/// forward pass marks the subtree).
pub(crate) fn subtree(sk: &Skeleton, root: JointIndex) -> Vec<bool> {
    let mut inside = vec![false; sk.len()];
    if let Some(r) = inside.get_mut(root as usize) {
        *r = true;
    }
    for (i, j) in sk.joints().iter().enumerate().skip(root as usize + 1) {
        if let Some(p) = j.parent {
            inside[i] = inside[p as usize];
        }
    }
    inside
}

/// The toe's deepest descendant (first by index among equals), or the toe:
/// where the foot ends, for its forward direction.
pub(crate) fn toe_end(sk: &Skeleton, toe: JointIndex) -> JointIndex {
    let inside = subtree(sk, toe);
    let mut best = (0usize, toe);
    let mut depth = vec![0usize; sk.len()];
    for (i, j) in sk.joints().iter().enumerate().skip(toe as usize + 1) {
        if let Some(p) = j.parent {
            if inside[i] {
                depth[i] = depth[p as usize] + 1;
                if depth[i] > best.0 {
                    best = (depth[i], i as JointIndex);
                }
            }
        }
    }
    best.1
}

/// Unit horizontal direction of `v`, or +Z (the character's forward) when
/// its horizontal part is shorter than `min_length`.
fn horizontal_direction(v: Vec3, min_length: f32) -> Vec3 {
    let h = v.with_y(0.0);
    if h.length() > min_length {
        h.normalize_or(Vec3::Z)
    } else {
        Vec3::Z
    }
}

/// Markers from the joints alone: ankle and toe end projected onto the
/// ground. Returns heel, tip (model space), length, width.
fn from_joints(ankle: Vec3, end: Vec3, ground: f32, leg_length: f32) -> (Vec3, Vec3, f32, f32) {
    let heel = ankle.with_y(ground);
    let tip = end.with_y(ground);
    let length = (tip - heel).length();
    if length < 0.01 * leg_length {
        let pad = POINT_PAD * leg_length;
        return (heel, heel, pad, pad);
    }
    (heel, tip, length, WIDTH_FROM_LENGTH * length)
}

/// Markers from the foot's vertices (see the module docs). Returns heel,
/// tip (model space), length, width.
fn from_sole(vertices: &[Vec3], forward: Vec3, foot: FootJoints) -> (Vec3, Vec3, f32, f32) {
    let across = Vec3::Y.cross(forward);
    let coords = |p: &Vec3| (p.dot(forward), p.dot(across));
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    let mut bottom = f32::INFINITY;
    for p in vertices {
        let (u, _) = coords(p);
        lo = lo.min(u);
        hi = hi.max(u);
        bottom = bottom.min(p.y);
    }
    let band = SOLE_BAND * (hi - lo);
    let sole = || vertices.iter().filter(move |p| p.y <= bottom + band);
    let (mut u0, mut u1, mut w0, mut w1) = (
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::INFINITY,
        f32::NEG_INFINITY,
    );
    for p in sole() {
        let (u, w) = coords(p);
        (u0, u1, w0, w1) = (u0.min(u), u1.max(u), w0.min(w), w1.max(w));
    }
    let at = |u: f32, w: f32| forward * u + across * w + Vec3::Y * bottom;
    let floor = 0.01 * foot.leg_length;
    if foot.toe == foot.ankle && u1 - u0 < POINT_FOOT * foot.leg_length {
        let centre = at(0.5 * (u0 + u1), 0.5 * (w0 + w1));
        return (centre, centre, (u1 - u0).max(floor), (w1 - w0).max(floor));
    }
    let slice = END_SLICE * (u1 - u0);
    let mean_across = |keep: &dyn Fn(f32) -> bool| {
        let (mut sum, mut count) = (0.0f64, 0u32);
        for p in sole() {
            let (u, w) = coords(p);
            if keep(u) {
                sum += f64::from(w);
                count += 1;
            }
        }
        // The extreme vertex itself always passes, so count >= 1.
        (sum / f64::from(count.max(1))) as f32
    };
    let heel = at(u0, mean_across(&|u| u <= u0 + slice));
    let tip = at(u1, mean_across(&|u| u >= u1 - slice));
    let length = (tip - heel).with_y(0.0).length().max(floor);
    (heel, tip, length, (w1 - w0).max(floor))
}

/// A model-space point in a joint's space.
fn to_joint_space(joint: &Affine3A, p: Vec3) -> Vec3 {
    joint.inverse().transform_point3(p)
}

/// Skin matrices of every skin at one pose, so vertices can be placed.
pub(crate) struct Skinning {
    /// Per skin, per slot: `model[joint] · inverse_bind`.
    skins: Vec<Vec<Mat4>>,
}

impl Skinning {
    /// Buffers sized by the model's skins (which the model holds anyway).
    pub(crate) fn new(model: &Model) -> Self {
        Self {
            skins: model
                .skins
                .iter()
                .map(|s| vec![Mat4::IDENTITY; s.joints.len()])
                .collect(),
        }
    }

    /// Recomputes the skin matrices for a pose; slots naming a joint
    /// outside `matrices` keep the identity (the importer never makes
    /// them, this only keeps hostile models from panicking).
    pub(crate) fn update(&mut self, model: &Model, matrices: &[Affine3A]) {
        for (skin, out) in model.skins.iter().zip(&mut self.skins) {
            for ((slot, &joint), ibm) in out.iter_mut().zip(&skin.joints).zip(&skin.inverse_bind) {
                if let Some(m) = matrices.get(joint as usize) {
                    *slot = Mat4::from(*m) * *ibm;
                }
            }
        }
    }

    /// Calls `f(joint, position)` for every vertex that follows the
    /// skeleton: skinned vertices with their dominant joint (the first of
    /// equal largest weights), rigid-mesh vertices with their joint.
    /// Static meshes do not move with the character and are skipped, as
    /// are malformed meshes (mismatched attribute lengths, bad slots).
    pub(crate) fn for_each_vertex(
        &self,
        model: &Model,
        matrices: &[Affine3A],
        mut f: impl FnMut(JointIndex, Vec3),
    ) {
        for mesh in &model.meshes {
            match mesh.attachment {
                Attachment::Skin(s) => {
                    let (Some(skin), Some(mats)) = (model.skins.get(s), self.skins.get(s)) else {
                        continue;
                    };
                    if mesh.joints.len() != mesh.positions.len()
                        || mesh.weights.len() != mesh.positions.len()
                    {
                        continue;
                    }
                    for ((p, slots), weights) in
                        mesh.positions.iter().zip(&mesh.joints).zip(&mesh.weights)
                    {
                        if let Some((joint, pos)) = skin_vertex(*p, slots, weights, mats, skin) {
                            f(joint, pos);
                        }
                    }
                }
                Attachment::Joint(j) => {
                    if let Some(m) = matrices.get(j as usize) {
                        for p in &mesh.positions {
                            f(j, m.transform_point3(*p));
                        }
                    }
                }
                Attachment::Static(_) => {}
            }
        }
    }
}

impl Skinning {
    /// Like [`Skinning::for_each_vertex`], but only for vertices whose
    /// joint `keep` marks, skipping the skinning of the others.
    pub(crate) fn for_each_vertex_of(
        &self,
        model: &Model,
        matrices: &[Affine3A],
        keep: &[bool],
        mut f: impl FnMut(Vec3),
    ) {
        let kept = |j: JointIndex| keep.get(j as usize).copied().unwrap_or(false);
        for mesh in &model.meshes {
            match mesh.attachment {
                Attachment::Skin(s) => {
                    let (Some(skin), Some(mats)) = (model.skins.get(s), self.skins.get(s)) else {
                        continue;
                    };
                    if mesh.joints.len() != mesh.positions.len()
                        || mesh.weights.len() != mesh.positions.len()
                    {
                        continue;
                    }
                    for ((p, slots), weights) in
                        mesh.positions.iter().zip(&mesh.joints).zip(&mesh.weights)
                    {
                        let slot = dominant_slot(slots, weights);
                        if skin.joints.get(slot).is_some_and(|&j| kept(j)) {
                            if let Some((_, pos)) = skin_vertex(*p, slots, weights, mats, skin) {
                                f(pos);
                            }
                        }
                    }
                }
                Attachment::Joint(j) => {
                    if let (true, Some(m)) = (kept(j), matrices.get(j as usize)) {
                        for p in &mesh.positions {
                            f(m.transform_point3(*p));
                        }
                    }
                }
                Attachment::Static(_) => {}
            }
        }
    }
}

/// The skin slot with the largest weight (the first of equals).
fn dominant_slot(slots: &[u16; 4], weights: &[f32; 4]) -> usize {
    let mut best = (f32::NEG_INFINITY, 0usize);
    for (&slot, &w) in slots.iter().zip(weights) {
        if w > best.0 {
            best = (w, slot as usize);
        }
    }
    best.1
}

/// One linear-blend-skinned vertex and its dominant joint; `None` when a
/// slot is out of range.
fn skin_vertex(
    p: Vec3,
    slots: &[u16; 4],
    weights: &[f32; 4],
    mats: &[Mat4],
    skin: &crate::Skin,
) -> Option<(JointIndex, Vec3)> {
    let mut pos = Vec3::ZERO;
    for (&slot, &w) in slots.iter().zip(weights) {
        if w != 0.0 {
            pos += w * mats.get(slot as usize)?.transform_point3(p);
        }
    }
    let joint = *skin.joints.get(dominant_slot(slots, weights))?;
    Some((joint, pos))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Joint, Mesh, Skin, Transform};
    use glam::Quat;

    fn joint(name: &str, parent: Option<JointIndex>, t: Vec3) -> Joint {
        Joint {
            name: name.into(),
            parent,
            rest: Transform::from_translation_rotation(t, Quat::IDENTITY),
        }
    }

    /// Shin, foot (ankle 0.1 up) and toe; a 0.3 × 0.1 sole box on the
    /// ground from z = -0.05 to 0.25, skinned to the foot (rear) and toe
    /// (front) through inverse binds that are not the identity.
    fn foot_model() -> (Model, Vec<Affine3A>) {
        let sk = Skeleton::new(vec![
            joint("shin", None, Vec3::new(0.2, 0.5, 0.0)),
            joint("foot", Some(0), Vec3::new(0.0, -0.4, 0.0)),
            joint("toe", Some(1), Vec3::new(0.0, -0.08, 0.15)),
        ])
        .unwrap();
        let rest = {
            let mut m = vec![Affine3A::IDENTITY; 3];
            crate::pose::model_space(&sk, sk.rest_pose().locals(), &mut m);
            m
        };
        let mut positions = Vec::new();
        let mut joints = Vec::new();
        for (x, z, y) in itertools(&[0.15, 0.25], &[-0.05, 0.1, 0.25], &[0.0, 0.05]) {
            positions.push(Vec3::new(x, y, z));
            // Slot 0 is the foot, slot 1 the toe: front vertices are 90 %
            // toe, rear ones 80 % foot.
            joints.push(if z > 0.12 {
                [1u16, 0, 0, 0]
            } else {
                [0, 1, 0, 0]
            });
        }
        let weights = joints
            .iter()
            .map(|j| {
                if j[0] == 1 {
                    [0.9, 0.1, 0.0, 0.0]
                } else {
                    [0.8, 0.2, 0.0, 0.0]
                }
            })
            .collect();
        let skin = Skin {
            name: None,
            joints: vec![1, 2],
            inverse_bind: vec![Mat4::from(rest[1]).inverse(), Mat4::from(rest[2]).inverse()],
        };
        let mesh = Mesh {
            name: None,
            attachment: Attachment::Skin(0),
            normals: vec![Vec3::Y; positions.len()],
            positions,
            uvs: Vec::new(),
            joints,
            weights,
            indices: Vec::new(),
            material: None,
        };
        let model = Model {
            skeleton: sk,
            clips: Vec::new(),
            skins: vec![skin],
            meshes: vec![mesh],
            materials: Vec::new(),
            images: Vec::new(),
            warnings: Vec::new(),
        };
        (model, rest)
    }

    fn itertools(xs: &[f32], zs: &[f32], ys: &[f32]) -> Vec<(f32, f32, f32)> {
        let mut v = Vec::new();
        for &x in xs {
            for &z in zs {
                for &y in ys {
                    v.push((x, z, y));
                }
            }
        }
        v
    }

    #[test]
    fn sole_box_gives_heel_tip_length_width() {
        let (model, rest) = foot_model();
        let foot = FootJoints {
            ankle: 1,
            toe: 2,
            leg_length: 0.4,
        };
        let m = measure(&model, &rest, foot, 0.0).unwrap();
        let heel = rest[1].transform_point3(m.heel_offset);
        let tip = rest[2].transform_point3(m.toe_tip_offset);
        assert!(heel.distance(Vec3::new(0.2, 0.0, -0.05)) < 1e-5, "{heel}");
        assert!(tip.distance(Vec3::new(0.2, 0.0, 0.25)) < 1e-5, "{tip}");
        assert!((m.foot_length - 0.3).abs() < 1e-5);
        assert!((m.foot_width - 0.1).abs() < 1e-5);
    }

    #[test]
    fn skinning_uses_inverse_bind_and_weights() {
        let (model, rest) = foot_model();
        // Lift the toe joint by 0.1: front vertices (90 % toe) rise 0.09,
        // rear ones (20 % toe) 0.02.
        let mut posed = rest.clone();
        posed[2].translation += glam::Vec3A::new(0.0, 0.1, 0.0);
        let mut s = Skinning::new(&model);
        s.update(&model, &posed);
        let mut seen = Vec::new();
        s.for_each_vertex(&model, &posed, |j, p| seen.push((j, p)));
        for ((j, p), orig) in seen.iter().zip(&model.meshes[0].positions) {
            let rise = if orig.z > 0.12 { 0.09 } else { 0.02 };
            assert!((p.y - orig.y - rise).abs() < 1e-5, "{p} from {orig}");
            assert_eq!(*j, if orig.z > 0.12 { 2 } else { 1 });
        }
    }

    #[test]
    fn without_mesh_markers_come_from_projected_joints() {
        let (mut model, rest) = foot_model();
        model.meshes.clear();
        let foot = FootJoints {
            ankle: 1,
            toe: 2,
            leg_length: 0.4,
        };
        let m = measure(&model, &rest, foot, -0.01).unwrap();
        let heel = rest[1].transform_point3(m.heel_offset);
        let tip = rest[2].transform_point3(m.toe_tip_offset);
        assert!(heel.distance(Vec3::new(0.2, -0.01, 0.0)) < 1e-5);
        assert!(tip.distance(Vec3::new(0.2, -0.01, 0.15)) < 1e-5);
        assert!((m.foot_width - WIDTH_FROM_LENGTH * 0.15).abs() < 1e-5);
        // A foot with nothing below the ankle is a point pad.
        let point = FootJoints {
            ankle: 2,
            toe: 2,
            leg_length: 0.5,
        };
        let p = measure(&model, &rest, point, 0.0).unwrap();
        assert_eq!(p.heel_offset, p.toe_tip_offset);
        assert!((p.foot_length - POINT_PAD * 0.5).abs() < 1e-6);
    }

    #[test]
    fn degenerate_inputs_are_errors_not_panics() {
        let (model, rest) = foot_model();
        let bad = FootJoints {
            ankle: 9,
            toe: 2,
            leg_length: 0.4,
        };
        assert!(measure(&model, &rest, bad, 0.0).is_err());
        let zero_leg = FootJoints {
            ankle: 1,
            toe: 2,
            leg_length: 0.0,
        };
        assert!(measure(&model, &rest, zero_leg, 0.0).is_err());
        let mut squashed = rest.clone();
        squashed[1] = Affine3A::from_scale(Vec3::ZERO);
        let ok = FootJoints {
            ankle: 1,
            toe: 2,
            leg_length: 0.4,
        };
        assert!(measure(&model, &squashed, ok, 0.0).is_err());
        assert!(measure(&model, &rest[..2], ok, 0.0).is_err());
    }
}
