//! SPEC 2.1: play one loop and record the heel and toe-tip markers of every
//! leg in character space, heights above the clip's floor. Root motion is
//! removed here (SPEC §0): the body's horizontal drift over the loop is
//! subtracted linearly, so every later step sees an in-place cycle.

use super::{
    seam::{self, LoopSpan},
    AnalysisOptions,
};
use crate::{pose::model_space, Clip, Error, Model, Rig, Wrap};
use glam::{Affine3A, Vec3};
use serde::{Deserialize, Serialize};

/// One leg's markers over the loop; sample `i` is at loop time
/// `i / n * period` from the loop's start.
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
    /// Largest model-space distance of any joint between the clip's last
    /// and first pose after drift removal (does the clip loop?).
    pub loop_gap: f32,
    /// Largest distance any joint moves in one key interval: what the
    /// loop gap is measured against ([`seam`]).
    pub frame_motion: f32,
    /// The loop within the clip; `duration` is its period.
    pub span: LoopSpan,
    /// True when the clip is sampled as authored (a clean loop).
    pub as_authored: bool,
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

/// Samples one loop of `clip` ([`seam::find`]): over its period from the
/// loop's start, the bridge past a clip that ends short interpolated back
/// to the first pose, and what is left of the seam spread over the loop,
/// so the curves close.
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
    let mut pose = sk.rest_pose();
    let mut ms = vec![Affine3A::IDENTITY; sk.len()];
    let body = body_joint(model, rig);
    // Every joint, then each leg's heel and toe-tip markers, at clip time
    // `t` (clamped sampling reaches the last key exactly).
    let mut points = |t: f32| -> Vec<Vec3> {
        clip.sample(sk, t, Wrap::Clamp, &mut pose);
        model_space(sk, pose.locals(), &mut ms);
        let mut v: Vec<Vec3> = ms.iter().map(|m| m.translation.into()).collect();
        for leg in &rig.legs {
            v.push(ms[leg.ankle as usize].transform_point3(leg.heel_offset));
            v.push(ms[leg.toe as usize].transform_point3(leg.toe_tip_offset));
        }
        v
    };
    let leg_length = {
        let at_start = points(0.0);
        rig.mean_leg_length(|j| at_start[j as usize])
    };
    let seam = seam::find(model, clip, body, leg_length);
    let duration = seam.span.period_s;
    let n = sample_count(duration, options);
    let root_motion = seam.drift;
    let looped = Looped::new(&seam, &mut points);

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
    let k = sk.len();
    let mut sum = vec![Vec3::ZERO; k];
    let track_body = k <= 256;
    let mut all: Vec<Vec3> = Vec::with_capacity(if track_body { n * k } else { 0 });
    for i in 0..n {
        let u = i as f32 / n as f32;
        let p = looped.at(u, &mut points);
        let drift = root_motion * u + ground;
        for (l, curves) in legs.iter_mut().enumerate() {
            curves.heel.push(p[k + 2 * l] - drift);
            curves.toe.push(p[k + 2 * l + 1] - drift);
        }
        for (j, q) in p[..k].iter().enumerate() {
            let q = *q - drift;
            sum[j] += q;
            if track_body {
                all.push(q);
            }
        }
    }
    let body_motion = if track_body {
        farthest_from_mean(&all, &sum, n)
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
        loop_gap: seam.gap_m,
        frame_motion: seam.frame_motion_m,
        span: seam.span,
        as_authored: seam.as_authored,
        body_motion,
        leg_length,
        samples_per_key: seam::key_spacing(clip) / duration.max(1e-6) * n as f32,
    })
}

/// Largest distance of any point from its joint's mean: `all` holds
/// `sums.len()` points per sample over `n` samples.
fn farthest_from_mean(all: &[Vec3], sums: &[Vec3], n: usize) -> f32 {
    let mean: Vec<Vec3> = sums.iter().map(|s| *s / n as f32).collect();
    all.iter()
        .enumerate()
        .map(|(i, p)| (*p - mean[i % mean.len()]).length())
        .fold(0.0, f32::max)
}

/// The points (joints, then markers) at a fraction of the clip's loop
/// ([`seam`]): the clip as authored, or from the loop's start, over the
/// bridge past a clip that ends short interpolated from its last pose to
/// its first, and with what the period misses of the first pose spread
/// over the loop when it ends inside the clip.
struct Looped {
    seam: seam::Seam,
    start: Vec<Vec3>,
    end: Vec<Vec3>,
    residual: Vec<Vec3>,
}

impl Looped {
    fn new(seam: &seam::Seam, points: &mut impl FnMut(f32) -> Vec<Vec3>) -> Self {
        let LoopSpan {
            start_s: t0,
            end_s: t1,
            period_s: period,
        } = seam.span;
        let (start, end) = (points(t0), points(t1));
        let residual = if seam.as_authored || period > t1 - t0 {
            Vec::new()
        } else {
            // Drift kept: the next loop starts where the body has gone.
            let at_period = points(t0 + period);
            start
                .iter()
                .zip(&at_period)
                .map(|(a, b)| *a + seam.drift - *b)
                .collect()
        };
        Self {
            seam: *seam,
            start,
            end,
            residual,
        }
    }

    fn at(&self, u: f32, points: &mut impl FnMut(f32) -> Vec<Vec3>) -> Vec<Vec3> {
        let LoopSpan {
            start_s: t0,
            end_s: t1,
            period_s: period,
        } = self.seam.span;
        let (tau, span) = (u * period, t1 - t0);
        let mut p = if self.seam.as_authored {
            points(u * period)
        } else if tau <= span {
            points(t0 + tau)
        } else {
            let w = (tau - span) / (period - span);
            self.end
                .iter()
                .zip(&self.start)
                .map(|(l, a)| l.lerp(*a + self.seam.drift, w))
                .collect()
        };
        for (q, r) in p.iter_mut().zip(&self.residual) {
            *q += *r * u;
        }
        p
    }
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
