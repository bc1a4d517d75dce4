//! SPEC 2.1: play one loop and record the heel and toe-tip markers of every
//! leg in character space, heights above the clip's floor. Root motion is
//! removed here (SPEC §0): the body's horizontal drift over the loop is
//! subtracted linearly, so every later step sees an in-place cycle.

use super::AnalysisOptions;
use crate::{pose::model_space, Clip, Error, Model, Rig, Wrap};
use glam::{Affine3A, Vec3};
use serde::{Deserialize, Serialize};

/// One leg's markers over the loop; sample `i` is at clip time
/// `i / n * duration`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegCurves {
    pub heel: Vec<Vec3>,
    pub toe: Vec<Vec3>,
    /// The foot base (SPEC 2.6), filled by the foot-base step.
    pub base: Vec<Vec3>,
    /// Balance 0 (heel down) … 1 (toe down), per sample.
    pub balance: Vec<f32>,
}

/// Everything sampled from one clip.
#[derive(Clone, Debug)]
pub struct Samples {
    pub n: usize,
    pub duration: f32,
    pub legs: Vec<LegCurves>,
    /// Horizontal drift removed, per loop.
    pub root_motion: Vec3,
    /// Largest model-space distance of any joint between the loop's first
    /// and last pose after drift removal (does the clip loop?).
    pub loop_gap: f32,
    /// Largest distance any joint moves from its mean position over the
    /// loop (is the body still?), after drift removal.
    pub body_motion: f32,
    /// Mean length of the legs along their chains at the first pose: the
    /// character's size, for relative thresholds.
    pub leg_length: f32,
    /// Typical spacing of the clip's keys, in samples: between keys the
    /// motion is interpolated, so shapes finer than this are not the
    /// animator's.
    pub samples_per_key: f32,
}

/// How many samples a clip gets: one per `sample_interval`, clamped.
pub fn sample_count(duration: f32, options: &AnalysisOptions) -> usize {
    let n = (duration / options.sample_interval.max(1e-4)).round();
    let n = if n.is_finite() {
        n as usize
    } else {
        options.max_samples
    };
    n.clamp(options.min_samples.max(8), options.max_samples.max(8))
}

pub fn sample(
    model: &Model,
    clip: &Clip,
    rig: &Rig,
    options: &AnalysisOptions,
) -> Result<Samples, Error> {
    let sk = &model.skeleton;
    for leg in &rig.legs {
        for &j in [leg.ankle, leg.toe, leg.hip].iter().chain(&leg.chain) {
            if j as usize >= sk.len() {
                return Err(Error::Invalid(format!(
                    "leg '{}' names joint {j}, outside the skeleton",
                    leg.name
                )));
            }
        }
    }
    let duration = clip.duration();
    let n = sample_count(duration, options);
    let mut pose = sk.rest_pose();
    let mut ms = vec![Affine3A::IDENTITY; sk.len()];
    let body = body_joint(model, rig);

    // Drift of the body over one loop: the pose at the end minus the pose
    // at the start (clamped sampling reaches the last key exactly).
    let at = |t: f32, pose: &mut crate::Pose, ms: &mut [Affine3A]| {
        clip.sample(sk, t, Wrap::Clamp, pose);
        model_space(sk, pose.locals(), ms);
    };
    at(0.0, &mut pose, &mut ms);
    let first: Vec<Vec3> = ms.iter().map(|m| m.translation.into()).collect();
    let leg_length = rig
        .legs
        .iter()
        .map(|l| {
            l.chain
                .windows(2)
                .map(|w| first[w[0] as usize].distance(first[w[1] as usize]))
                .sum::<f32>()
        })
        .sum::<f32>()
        / rig.legs.len().max(1) as f32;
    at(duration, &mut pose, &mut ms);
    let last: Vec<Vec3> = ms.iter().map(|m| m.translation.into()).collect();
    let d = last[body] - first[body];
    let root_motion = Vec3::new(d.x, 0.0, d.z);
    let loop_gap = first
        .iter()
        .zip(&last)
        .map(|(a, b)| (*b - root_motion - *a).length())
        .fold(0.0, f32::max);

    let ground = Vec3::new(0.0, rig.ground_height, 0.0);
    let mut legs: Vec<LegCurves> = rig
        .legs
        .iter()
        .map(|_| LegCurves {
            heel: Vec::with_capacity(n),
            toe: Vec::with_capacity(n),
            ..Default::default()
        })
        .collect();
    let mut sum = vec![Vec3::ZERO; sk.len()];
    let mut all: Vec<Vec3> = Vec::with_capacity(n * sk.len().min(256));
    let track_body = sk.len() <= 256;
    for i in 0..n {
        let u = i as f32 / n as f32;
        at(u * duration, &mut pose, &mut ms);
        let drift = root_motion * u + ground;
        for (leg, curves) in rig.legs.iter().zip(&mut legs) {
            let heel = ms[leg.ankle as usize].transform_point3(leg.heel_offset) - drift;
            let toe = ms[leg.toe as usize].transform_point3(leg.toe_tip_offset) - drift;
            curves.heel.push(heel);
            curves.toe.push(toe);
        }
        for (j, m) in ms.iter().enumerate() {
            let p = Vec3::from(m.translation) - drift;
            sum[j] += p;
            if track_body {
                all.push(p);
            }
        }
    }
    let body_motion = if track_body {
        let k = sk.len();
        let mean: Vec<Vec3> = sum.iter().map(|s| *s / n as f32).collect();
        all.iter()
            .enumerate()
            .map(|(i, p)| (*p - mean[i % k]).length())
            .fold(0.0, f32::max)
    } else {
        0.0
    };
    let finite = legs
        .iter()
        .all(|l| l.heel.iter().chain(&l.toe).all(|p| p.is_finite()));
    if !finite {
        return Err(Error::Invalid(format!(
            "clip '{}' produces non-finite marker positions",
            clip.name
        )));
    }
    Ok(Samples {
        n,
        duration,
        legs,
        root_motion,
        loop_gap,
        body_motion,
        leg_length,
        samples_per_key: key_spacing(clip) / duration.max(1e-6) * n as f32,
    })
}

/// Median spacing of consecutive keys over all tracks, seconds (0 for a
/// single pose).
fn key_spacing(clip: &Clip) -> f32 {
    let mut gaps: Vec<f32> = clip
        .tracks()
        .iter()
        .flat_map(|t| t.times().windows(2).map(|w| w[1] - w[0]))
        .filter(|g| *g > 0.0)
        .collect();
    if gaps.is_empty() {
        return 0.0;
    }
    let mid = gaps.len() / 2;
    *gaps.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// The joint that carries the body: the deepest common ancestor of every
/// leg's hip (the pelvis of a biped, the root of anything else).
fn body_joint(model: &Model, rig: &Rig) -> usize {
    let sk = &model.skeleton;
    let ancestors = |j: u16| {
        let mut v = Vec::new();
        let mut c = j;
        while let Some(p) = sk.parent(c) {
            v.push(p);
            c = p;
        }
        v
    };
    let mut common = ancestors(rig.legs[0].hip);
    for leg in &rig.legs[1..] {
        let a = ancestors(leg.hip);
        common.retain(|j| a.contains(j));
    }
    // `common` is ordered from the deepest ancestor up.
    common.first().map_or(0, |&j| j as usize)
}
