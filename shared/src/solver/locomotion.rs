//! Everything about a character asset the solver reads every tick and
//! never writes: the model, its legs, the analysed clips as played
//! (forwards and backwards), the blend set, the scaled parameters.

use crate::{
    analysis::{self, cycle, AnalysisOptions, ClipAnalysis, ClipKind},
    blend::{CycleRules, GroupSpec, MotionSet},
    params::Params,
    Error, Model, Rig,
};
use std::sync::Arc;

/// Sideways stride per cycle (leg lengths) a character may take without a
/// clip that steps sideways.
pub const LATERAL_STRIDE: f32 = 0.6;

/// Shared setup of one character asset (wrap in an `Arc` and hand it to
/// every character that uses the asset).
#[derive(Clone, Debug)]
pub struct Locomotion {
    pub model: Arc<Model>,
    pub rig: Rig,
    /// Parameters already scaled to the model's leg length, with the ground
    /// hugging resolved for its number of legs.
    pub params: Params,
    pub motions: MotionSet,
    /// Per motion of `motions`, its analysis as played (reversed for the
    /// backwards copies).
    pub played: Vec<ClipAnalysis>,
    pub rules: CycleRules,
    /// Mean leg length along the chains at the rest pose.
    pub leg_length: f32,
    /// How far a foot may step sideways per cycle: the widest sideways
    /// stride of any cycle, and at least `LATERAL_STRIDE` (0.6) leg lengths.
    pub lateral_stride: f32,
    /// Mean height of the hip joints over the ground in the rest pose
    /// (character space): where the body leans about.
    pub hip_height: f32,
    /// Per leg, which way its knee (the chain's second joint) stands off
    /// the hip → tip line as animated (character space, unit): the pole
    /// for a frame in which the leg is straight.
    pub knee_directions: Vec<glam::Vec3>,
    /// Per leg, where along its foot the ankle stands (0 over the heel, 1
    /// over the toe tip; rest pose): the point the leg's weight comes down
    /// on. Stepping up over a crest, the foot lies on the surface under it.
    pub ankle_along_foot: Vec<f32>,
    /// Per leg, every joint its chain carries and the index in the chain
    /// of the deepest chain joint above it (or itself): what turning
    /// that chain joint moves (`floor_lift`).
    pub carried: Vec<Vec<(u16, u8)>>,
}

impl Locomotion {
    /// Analyses every clip of `model` with the default options and builds
    /// the setup: the usual way from an imported model and its rig.
    /// A model without a grounded clip gains a standing pose derived from
    /// its cycles ([`analysis::standing`]).
    pub fn analyse(model: Arc<Model>, rig: Rig, params: &Params) -> Result<Self, Error> {
        let mut model = Arc::unwrap_or_clone(model);
        let analyses = analysis::analyse_model(&mut model, &rig, &AnalysisOptions::default())?;
        Self::new(Arc::new(model), rig, analyses, params)
    }

    /// Builds the setup from a model, its rig and the analyses of its
    /// clips (one per clip, as `analysis::analyse_all` returns them).
    pub fn new(
        model: Arc<Model>,
        rig: Rig,
        analyses: Vec<ClipAnalysis>,
        params: &Params,
    ) -> Result<Self, Error> {
        let groups = rig.groups.clone();
        Self::grouped(model, rig, analyses, params, &groups)
    }

    /// [`Locomotion::new`] with the clips in motion groups (SPEC 1; see
    /// [`MotionSet::grouped`]): a character then blends its styles by the
    /// weights the game gives [`Character::set_group_weights`](super::Character::set_group_weights).
    /// No groups: one group of every cycle and the first grounded clip.
    /// ([`Locomotion::new`] takes the groups of the rig, `Rig::groups`.)
    pub fn grouped(
        model: Arc<Model>,
        rig: Rig,
        analyses: Vec<ClipAnalysis>,
        params: &Params,
        groups: &[GroupSpec],
    ) -> Result<Self, Error> {
        params.validate()?;
        if analyses.len() != model.clips.len() {
            return Err(Error::Invalid(format!(
                "{} analyses for {} clips",
                analyses.len(),
                model.clips.len()
            )));
        }
        if !analyses.iter().any(|a| a.kind == ClipKind::Grounded) {
            return Err(Error::Invalid(
                "no grounded clip (idle) among the analyses: the solver needs one to stand \
                 still, and derives one only from a walk or run cycle (analysis::analyse_model); \
                 the analysis says for each clip why it is not one"
                    .into(),
            ));
        }
        let model = close_seams(model, &analyses)?;
        let motions = MotionSet::grouped(&analyses, groups, true)?;
        let played = motions
            .motions()
            .iter()
            .map(|m| {
                let a = &analyses[m.clip];
                if m.reversed != a.reversed {
                    cycle::reversed(a)
                } else {
                    a.clone()
                }
            })
            .collect();
        let leg_length = rest_leg_length(&model, &rig);
        let knee_directions = knee_directions(&model, &rig, &analyses);
        let ankle_along_foot = ankle_along_foot(&model, &rig);
        let carried = rig
            .legs
            .iter()
            .map(|leg| {
                (0..model.skeleton.len() as u16)
                    .filter_map(|j| {
                        let k = super::leg_ik::carrier(&model.skeleton, &leg.chain, j)?;
                        Some((j, u8::try_from(k).ok()?))
                    })
                    .collect()
            })
            .collect();
        let hip_height = rest_hip_height(&model, &rig);
        let lateral_stride = motions
            .motions()
            .iter()
            .filter(|m| m.kind == ClipKind::Cycle)
            .map(|m| m.velocity.x.abs() * m.duration_s)
            .fold(LATERAL_STRIDE * leg_length, f32::max);
        let mut params = params.scaled_for(leg_length);
        let (hug_x, hug_z) = params.ground_hug_for(rig.legs.len());
        params.ground_hug_x = Some(hug_x);
        params.ground_hug_z = Some(hug_z);
        let rules = CycleRules {
            max_step_duration: params.max_step_duration,
            max_step_rotation_deg: params.max_step_rotation_deg,
            max_step_acceleration: params.max_step_acceleration,
        };
        Ok(Self {
            model,
            rig,
            params,
            motions,
            played,
            rules,
            leg_length,
            knee_directions,
            ankle_along_foot,
            carried,
            hip_height,
            lateral_stride,
        })
    }
}

/// The model with every clip the solver loops (cycles and grounded
/// poses) whose loop is not the clip as authored replaced by the clip
/// played over its loop ([`analysis::seam::closed`]): its end then joins
/// its start without a pop, and the analysis' times are the clip's.
fn close_seams(model: Arc<Model>, analyses: &[ClipAnalysis]) -> Result<Arc<Model>, Error> {
    let looped = |a: &ClipAnalysis| a.kind != ClipKind::Other && a.seam.is_some();
    if !analyses.iter().any(looped) {
        return Ok(model);
    }
    let mut m = (*model).clone();
    for (clip, a) in m.clips.iter_mut().zip(analyses) {
        if let (true, Some(span)) = (looped(a), a.seam) {
            *clip = analysis::seam::closed(clip, &span, a.root_motion, &model.skeleton)?;
        }
    }
    Ok(Arc::new(m))
}

fn rest_leg_length(model: &Model, rig: &Rig) -> f32 {
    let sk = &model.skeleton;
    let mut ms = crate::ModelSpace::new(sk);
    ms.compute(sk, &sk.rest_pose());
    rig.mean_leg_length(|j| glam::Vec3::from(ms.get(j as usize).translation))
}

/// Per leg, the ankle's place along the heel → toe tip line in the rest
/// pose, as a fraction of it (0.5 for a foot with no length).
fn ankle_along_foot(model: &Model, rig: &Rig) -> Vec<f32> {
    let sk = &model.skeleton;
    let mut ms = crate::ModelSpace::new(sk);
    ms.compute(sk, &sk.rest_pose());
    rig.legs
        .iter()
        .map(|leg| {
            let ankle = ms.get(leg.ankle as usize);
            let heel = ankle.transform_point3(leg.heel_offset);
            let toe = ms
                .get(leg.toe as usize)
                .transform_point3(leg.toe_tip_offset);
            let along = toe - heel;
            let a = (ankle.transform_point3(glam::Vec3::ZERO) - heel).dot(along)
                / along.length_squared();
            if a.is_finite() {
                a.clamp(0.0, 1.0)
            } else {
                0.5
            }
        })
        .collect()
}

/// Per leg, the mean direction in which the knee stands off the hip → tip
/// line over the rest pose and the cycles (16 samples of each); forward
/// (+Z) when the leg never bends.
fn knee_directions(model: &Model, rig: &Rig, analyses: &[ClipAnalysis]) -> Vec<glam::Vec3> {
    use glam::Vec3;
    let sk = &model.skeleton;
    let mut ms = crate::ModelSpace::new(sk);
    let mut pose = sk.rest_pose();
    let mut sums = vec![Vec3::ZERO; rig.legs.len()];
    let mut add = |ms: &crate::ModelSpace| {
        for (sum, leg) in sums.iter_mut().zip(&rig.legs) {
            let (Some(&hip), Some(&knee), Some(&tip)) =
                (leg.chain.first(), leg.chain.get(1), leg.chain.last())
            else {
                continue;
            };
            let p = |j: u16| Vec3::from(ms.get(j as usize).translation);
            let line = (p(tip) - p(hip)).normalize_or_zero();
            let off = p(knee) - p(hip);
            *sum += off - line * off.dot(line);
        }
    };
    ms.compute(sk, &pose);
    add(&ms);
    for (clip, a) in model.clips.iter().zip(analyses) {
        if a.kind != ClipKind::Cycle {
            continue;
        }
        for k in 0..16 {
            let t = clip.duration() * k as f32 / 16.0;
            clip.sample(sk, t, crate::Wrap::Loop, &mut pose);
            ms.compute(sk, &pose);
            add(&ms);
        }
    }
    sums.into_iter().map(|s| s.normalize_or(Vec3::Z)).collect()
}

fn rest_hip_height(model: &Model, rig: &Rig) -> f32 {
    let sk = &model.skeleton;
    let mut ms = crate::ModelSpace::new(sk);
    ms.compute(sk, &sk.rest_pose());
    let n = rig.legs.len().max(1) as f32;
    let sum: f32 = rig
        .legs
        .iter()
        .map(|l| ms.get(l.hip as usize).translation.y - rig.ground_height)
        .sum();
    (sum / n).max(0.0)
}
