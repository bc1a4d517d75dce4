//! Sampling the weighted clips at their synchronised times and blending
//! them into one local pose (SPEC 3.3–3.4): translations and scales by
//! weighted sum, rotations by the normalised weighted sum of
//! hemisphere-aligned quaternions (exact for two clips up to the
//! nlerp/slerp difference, order-independent for many).

use super::locomotion::Locomotion;
use crate::{analysis::ClipKind, math::cyclic, Pose, Wrap};
use glam::{Quat, Vec3, Vec4};

/// Scratch buffers for blending, sized once per character.
#[derive(Clone, Debug)]
pub struct BlendScratch {
    sample: Pose,
    rot: Vec<Vec4>,
    trans: Vec<Vec3>,
    scale: Vec<Vec3>,
}

impl BlendScratch {
    pub fn new(loco: &Locomotion) -> Self {
        let n = loco.model.skeleton.len();
        Self {
            sample: loco.model.skeleton.rest_pose(),
            rot: vec![Vec4::ZERO; n],
            trans: vec![Vec3::ZERO; n],
            scale: vec![Vec3::ZERO; n],
        }
    }
}

/// Below this weight a motion is not sampled at all.
const MIN_WEIGHT: f32 = 1e-4;

/// Writes the blend of every motion into `out`: cycles at shared
/// normalised time `phase` (each at its own offset; backwards copies
/// mirrored, a root-motion cycle's travel taken off so it plays in
/// place), the grounded pose at `idle_time` seconds. With `surge`,
/// the root joints carry the cycles' blended body surge
/// ([`crate::analysis::surge`]) and are lowered by the clips' blended
/// floors ([`crate::analysis::floor`]); without, the clips are as
/// authored.
pub fn blend(
    loco: &Locomotion,
    weights: &[f32],
    phase: f32,
    idle_time: f32,
    surge: bool,
    s: &mut BlendScratch,
    out: &mut Pose,
) {
    let sk = &loco.model.skeleton;
    s.rot.iter_mut().for_each(|v| *v = Vec4::ZERO);
    s.trans.iter_mut().for_each(|v| *v = Vec3::ZERO);
    s.scale.iter_mut().for_each(|v| *v = Vec3::ZERO);
    let mut total = 0.0;
    let mut offset = Vec3::ZERO;
    for ((m, &w), played) in loco.motions.motions().iter().zip(weights).zip(&loco.played) {
        if w.is_nan() || w <= MIN_WEIGHT {
            continue;
        }
        let clip = &loco.model.clips[m.clip];
        if surge {
            // Each clip's own floor onto the rig's ground.
            offset.y -= played.floor_m * w;
        }
        let t = if m.kind == ClipKind::Cycle {
            let u = cyclic(phase + m.phase_offset);
            if surge {
                // The played analysis is indexed by played time (its
                // surge reversed with it for a backwards copy).
                offset += crate::analysis::surge::at(&played.surge, u) * w;
            }
            let u = if m.reversed { cyclic(1.0 - u) } else { u };
            // Played in place: the travel a root-motion clip's root makes
            // by clip fraction `u` comes off (as the analysis took it off).
            let travel = if m.reversed {
                -played.root_motion
            } else {
                played.root_motion
            };
            offset -= travel * u * w;
            u * clip.duration()
        } else {
            idle_time
        };
        clip.sample(sk, t, Wrap::Loop, &mut s.sample);
        for (i, x) in s.sample.locals().iter().enumerate() {
            let q = Vec4::from(x.rotation);
            let q = if s.rot[i].dot(q) < 0.0 { -q } else { q };
            s.rot[i] += q * w;
            s.trans[i] += x.translation * w;
            s.scale[i] += x.scale * w;
        }
        total += w;
    }
    if total <= 0.0 {
        out.set_rest(sk);
        return;
    }
    for (i, x) in out.locals_mut().iter_mut().enumerate() {
        x.translation = s.trans[i] / total;
        x.scale = s.scale[i] / total;
        x.rotation = Quat::from_vec4(s.rot[i]).normalize();
        if !x.rotation.is_finite() {
            x.rotation = Quat::IDENTITY;
        }
    }
    // Root joints' locals are in character space: the whole body moves.
    let offset = offset / total;
    if offset != Vec3::ZERO && offset.is_finite() {
        for (x, j) in out.locals_mut().iter_mut().zip(sk.joints()) {
            if j.parent.is_none() {
                x.translation += offset;
            }
        }
    }
}
