//! Everything about a character asset the solver reads every tick and
//! never writes: the model, its legs, the analysed clips as played
//! (forwards and backwards), the blend set, the scaled parameters.

use crate::{
    analysis::{self, cycle, AnalysisOptions, ClipAnalysis, ClipKind},
    blend::{CycleRules, MotionSet},
    params::Params,
    Error, Model, Rig,
};
use std::sync::Arc;

/// Shared setup of one character asset (wrap in an `Arc` and hand it to
/// every character that uses the asset).
#[derive(Clone, Debug)]
pub struct Locomotion {
    pub model: Arc<Model>,
    pub rig: Rig,
    /// Parameters already scaled to the model's leg length.
    pub params: Params,
    pub motions: MotionSet,
    /// Per motion of `motions`, its analysis as played (reversed for the
    /// backwards copies).
    pub played: Vec<ClipAnalysis>,
    pub rules: CycleRules,
    /// Mean leg length along the chains at the rest pose.
    pub leg_length: f32,
}

impl Locomotion {
    /// Analyses every clip of `model` with the default options and builds
    /// the setup: the usual way from an imported model and its rig.
    pub fn analyse(model: Arc<Model>, rig: Rig, params: &Params) -> Result<Self, Error> {
        let analyses = analysis::analyse_all(&model, &rig, &AnalysisOptions::default())?;
        Self::new(model, rig, analyses, params)
    }

    /// Builds the setup from a model, its rig and the analyses of its
    /// clips (one per clip, as `analysis::analyse_all` returns them).
    pub fn new(
        model: Arc<Model>,
        rig: Rig,
        analyses: Vec<ClipAnalysis>,
        params: &Params,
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
                "no grounded clip (idle) among the analyses; the solver needs one to stand still"
                    .into(),
            ));
        }
        let motions = MotionSet::new(&analyses, true)?;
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
        let params = params.scaled_for(leg_length);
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
        })
    }
}

fn rest_leg_length(model: &Model, rig: &Rig) -> f32 {
    let sk = &model.skeleton;
    let mut ms = crate::ModelSpace::new(sk);
    ms.compute(sk, &sk.rest_pose());
    let p = |j: u16| glam::Vec3::from(ms.get(j as usize).translation);
    let total: f32 = rig
        .legs
        .iter()
        .map(|l| {
            l.chain
                .windows(2)
                .map(|w| p(w[0]).distance(p(w[1])))
                .sum::<f32>()
        })
        .sum();
    total / rig.legs.len().max(1) as f32
}
