//! A standing pose for a model without a grounded clip (ours; SPEC §3.1
//! blends towards one when the character stops, so the solver needs it).
//!
//! Derived from the model's first forward cycle: each leg as it is at its
//! own stance time (the moment its foot stands most firmly, under the
//! body, SPEC 2.4), everything else as it is at the moment of the cycle
//! that puts the hips most squarely over the feet. Every foot then stands
//! planted, the body balanced over them, as in an idle; the analysis of
//! the result, like any clip's, says where.

use super::{AnalysisOptions, ClipAnalysis, ClipKind};
use crate::{clip::Wrap, Clip, Error, Interpolation, Model, Property, Rig, Track};

/// How the derived pose is described in its analysis (`derived`).
pub fn description(cycle: &str) -> String {
    format!(
        "no grounded clip: a standing pose derived from '{cycle}', each leg at its \
         stance time, the body balanced over the feet"
    )
}

/// When no clip of `analyses` is grounded, a standing pose derived from
/// the first forward cycle, as a one-key clip, with its analysis; `None`
/// when there is a grounded clip already or no cycle to derive from.
pub fn derive(
    model: &Model,
    rig: &Rig,
    analyses: &[ClipAnalysis],
    options: &AnalysisOptions,
) -> Result<Option<(Clip, ClipAnalysis)>, Error> {
    if analyses.iter().any(|a| a.kind == ClipKind::Grounded) {
        return Ok(None);
    }
    let Some((clip, cycle)) = model
        .clips
        .iter()
        .zip(analyses)
        .find(|(_, a)| a.kind == ClipKind::Cycle && !a.reversed)
    else {
        return Ok(None);
    };
    let pose = compose(model, rig, clip, cycle);
    let standing = one_key_clip(model, &pose, &format!("{} (standing)", clip.name))?;
    let mut analysis = super::analyse(model, &standing, rig, options)?;
    analysis.derived = Some(description(&clip.name));
    Ok(Some((standing, analysis)))
}

/// Moments of the cycle tried for the body (everything that is not a leg).
const BODY_CANDIDATES: usize = 32;

/// The cycle's pose with each leg's joints taken at that leg's stance, and
/// the body at the moment that stands it most squarely over its feet (the
/// legs' stances come from different moments, and the body sways between
/// them).
fn compose(model: &Model, rig: &Rig, clip: &Clip, cycle: &ClipAnalysis) -> crate::Pose {
    let skeleton = &model.skeleton;
    let (start, period) = match cycle.seam {
        Some(s) => (s.start_s, s.period_s),
        None => (0.0, clip.duration()),
    };
    let at = |fraction: f32| {
        let mut pose = skeleton.rest_pose();
        clip.sample(skeleton, start + fraction * period, Wrap::Loop, &mut pose);
        pose
    };
    let legs: Vec<crate::Pose> = cycle.legs.iter().map(|l| at(l.stance_time)).collect();
    let mut world = vec![glam::Affine3A::IDENTITY; skeleton.len()];
    let mut best = (f32::INFINITY, skeleton.rest_pose());
    for k in 0..BODY_CANDIDATES {
        let mut pose = at(k as f32 / BODY_CANDIDATES as f32);
        for (leg, leg_pose) in rig.legs.iter().zip(&legs) {
            for j in (0..skeleton.len()).filter(|&j| belongs_to(skeleton, leg, j as u16)) {
                pose.locals_mut()[j] = leg_pose.locals()[j];
            }
        }
        crate::pose::model_space(skeleton, pose.locals(), &mut world);
        let off = imbalance(rig, &world);
        if off < best.0 {
            best = (off, pose);
        }
    }
    best.1
}

/// How far (horizontally) the hips' centre stands off the feet's (each
/// foot's middle, between heel and toe tip).
fn imbalance(rig: &Rig, world: &[glam::Affine3A]) -> f32 {
    let n = rig.legs.len() as f32;
    let (mut hips, mut feet) = (glam::Vec3::ZERO, glam::Vec3::ZERO);
    for l in &rig.legs {
        let heel = world[l.ankle as usize].transform_point3(l.heel_offset);
        let tip = world[l.toe as usize].transform_point3(l.toe_tip_offset);
        hips += glam::Vec3::from(world[l.hip as usize].translation) / n;
        feet += (heel + tip) / (2.0 * n);
    }
    (hips - feet).with_y(0.0).length()
}

/// Whether joint `j` moves with `leg`: its hip, the foot driving it (a
/// separate effector on IK-style rigs), or anything below either.
fn belongs_to(skeleton: &crate::Skeleton, leg: &crate::rig::Leg, j: u16) -> bool {
    let mut cur = Some(j);
    while let Some(c) = cur {
        if c == leg.hip || c == leg.ankle {
            return true;
        }
        cur = skeleton.joint(c).parent;
    }
    false
}

/// `pose` as a clip of one key per joint and property.
fn one_key_clip(model: &Model, pose: &crate::Pose, name: &str) -> Result<Clip, Error> {
    let mut tracks = Vec::with_capacity(pose.len() * 3);
    for (j, x) in pose.locals().iter().enumerate() {
        let j = j as u16;
        let key = |p, v: Vec<f32>| Track::new(j, p, Interpolation::Step, vec![0.0], v);
        tracks.push(key(
            Property::Translation,
            x.translation.to_array().to_vec(),
        )?);
        tracks.push(key(Property::Rotation, x.rotation.to_array().to_vec())?);
        tracks.push(key(Property::Scale, x.scale.to_array().to_vec())?);
    }
    Clip::new(name, tracks, &model.skeleton)
}
