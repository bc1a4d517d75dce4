//! Motion analysis of walk and run cycles: SPEC §2, step by step.
//!
//! For each clip and each leg: sample the heel and toe-tip markers over one
//! loop ([`sampling`]), find the axis of motion and the stance time
//! ([`stance`]), the foot base that slides along the ground whichever end
//! of the foot is down ([`footbase`]), the key times ([`keytimes`]), and
//! from those the slide, the cycle distance and direction, the native
//! speed and the normalised step shape ([`cycle`]). `classify` decides
//! whether a clip is a cycle, a grounded pose or neither.
//!
//! Times in [`LegCycle`] are cycle fractions **relative to the leg's stance
//! time** (stance = 0), as SPEC §0 prescribes; `(t + stance_time) mod 1`
//! gives the fraction of the clip.

mod classify;
pub mod cycle;
pub mod floor;
pub mod footbase;
pub mod footfalls;
pub mod keytimes;
pub mod plot;
pub mod report;
pub mod sampling;
pub mod seam;
pub mod stance;
pub mod standing;
pub mod surge;
pub mod take;

use crate::{Clip, Error, Model, Rig};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Knobs of the analysis; the defaults are the method's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AnalysisOptions {
    /// Sampling interval, seconds (thesis: 5 ms).
    pub sample_interval: f32,
    /// Fewest samples per loop, so short clips keep 0.01-cycle resolution.
    pub min_samples: usize,
    /// Most samples per loop, bounding the work for long clips.
    pub max_samples: usize,
    /// Sharpness `k` of the balance curve (SPEC 2.5).
    pub balance_sharpness: f32,
    /// Minimum roll duration `e`, cycle fraction (SPEC 2.7; original 0.2).
    pub min_roll: f32,
    /// Lift/strike searches stop above this fraction of the height range.
    pub lift_height: f32,
    /// ... but never more than this many leg lengths above where the
    /// marker stands: what counts as touching the ground is a matter of
    /// the character's size, not of how high its feet swing.
    pub contact_height: f32,
    /// Linear motion ends where the base speed differs from the stance
    /// speed by more than this fraction.
    pub linear_tolerance: f32,
    /// Spread of the second difference used to find bends, in samples at
    /// 200 samples per cycle (scaled with the actual count).
    pub bend_spread: f32,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self {
            sample_interval: 0.005,
            min_samples: 100,
            max_samples: 2000,
            balance_sharpness: 20.0,
            min_roll: 0.2,
            lift_height: 0.1,
            contact_height: 0.02,
            linear_tolerance: 0.5,
            bend_spread: 5.0,
        }
    }
}

/// What a clip is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClipKind {
    /// A walk or run loop.
    Cycle,
    /// An idle: feet planted, body nearly still.
    Grounded,
    /// Neither (a jump, a wave, a fall): not used for locomotion.
    Other,
}

/// One leg's analysis within one clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegCycle {
    /// When the foot stands most firmly, as a fraction of the clip.
    pub stance_time: f32,
    /// Foot begins to leave the ground (relative to stance).
    pub lift_time: f32,
    /// Foot fully in the air.
    pub liftoff_time: f32,
    /// Foot first touches down.
    pub strike_time: f32,
    /// Foot fully down.
    pub land_time: f32,
    /// `max(liftoff, lift + min_roll)`.
    pub postlift_time: f32,
    /// `min(strike, land - min_roll)`.
    pub preland_time: f32,
    /// Foot base at stance, on the ground (character space).
    pub stance_position: Vec3,
    /// Heel → toe at stance, on the ground, foot-length long.
    pub foot_direction: Vec3,
    /// Ground covered per cycle by this leg alone (metres).
    pub cycle_distance: f32,
    /// Direction of travel this leg implies (unit, on the ground; zero for
    /// grounded clips).
    pub cycle_direction: Vec3,
    /// Horizontal movement of the base between strike and liftoff.
    pub slide: Vec3,
    /// The animator's step shape: per sample from stance, the base
    /// relative to a point moving at cycle velocity, in a frame where the
    /// cycle direction is +Z, with z in cycle distances (0 at liftoff, 1 at
    /// strike) and y the height above ground in metres.
    pub trajectory: Vec<Vec3>,
}

/// A clip's analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClipAnalysis {
    pub name: String,
    pub kind: ClipKind,
    /// Why a clip is [`ClipKind::Other`].
    pub reason: Option<String>,
    pub duration_s: f32,
    /// Samples per loop.
    pub samples: usize,
    /// Mean over legs (SPEC 2.9).
    pub cycle_distance_m: f32,
    pub native_speed_mps: f32,
    /// Unit direction of travel in character space (zero if grounded).
    pub cycle_direction: Vec3,
    /// Horizontal root displacement over one loop that was removed to make
    /// the clip in place (zero for in-place clips).
    pub root_motion: Vec3,
    /// True when this analysis is of the clip played backwards (2.11).
    pub reversed: bool,
    pub legs: Vec<LegCycle>,
    /// Marker curves for plots and debug views, `[leg][sample]` (carried
    /// by `surge`).
    pub curves: Vec<sampling::LegCurves>,
    /// The body's offset per sample (character space) that keeps the
    /// planted feet moving steadily and on the floor ([`surge`]); empty
    /// when the clip needs none. The solver adds it to the pose's root.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub surge: Vec<Vec3>,
    /// The clip's own floor over the rig's ground height, metres: where
    /// its planted feet stand ([`floor`]). The markers above are read
    /// from it, and the solver lowers the pose's root by it.
    #[serde(default)]
    pub floor_m: f32,
    /// Where the loop lies in the clip when it is not the clip as
    /// authored ([`seam`]): times here are then loop times from its
    /// start, `duration_s` its period, and the clip is played through
    /// [`seam::closed`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seam: Option<seam::LoopSpan>,
    /// Set when the clip is not the model's own but derived by the
    /// analysis ([`standing`]): how.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derived: Option<String>,
}

impl ClipAnalysis {
    /// Native velocity: direction × speed.
    pub fn native_velocity(&self) -> Vec3 {
        self.cycle_direction * self.native_speed_mps
    }
}

/// Analyses one clip of `model` with legs `rig`.
pub fn analyse(
    model: &Model,
    clip: &Clip,
    rig: &Rig,
    options: &AnalysisOptions,
) -> Result<ClipAnalysis, Error> {
    if rig.legs.is_empty() {
        return Err(Error::Invalid("the rig has no legs".into()));
    }
    let samples = sampling::sample(model, clip, rig, options)?;
    Ok(classify::analyse_samples(clip, rig, &samples, options))
}

/// Analyses every clip of a model, cuts the loops and standing stretches
/// out of its takes ([`take`]), and, when none is a grounded pose,
/// derives a standing pose from its cycles ([`standing`]); what is cut or
/// derived joins the model's clips (after its own) with its analysis.
/// What every set-up path uses.
pub fn analyse_model(
    model: &mut Model,
    rig: &Rig,
    options: &AnalysisOptions,
) -> Result<Vec<ClipAnalysis>, Error> {
    let mut analyses = analyse_all(model, rig, options)?;
    for (clip, analysis) in takes(model, rig, &analyses, options)? {
        model.clips.push(clip);
        analyses.push(analysis);
    }
    if let Some((clip, analysis)) = standing::derive(model, rig, &analyses, options)? {
        model.clips.push(clip);
        analyses.push(analysis);
    }
    Ok(analyses)
}

/// The clips cut out of every take among the model's clips (a long clip
/// that does not loop), each with its analysis.
pub fn takes(
    model: &Model,
    rig: &Rig,
    analyses: &[ClipAnalysis],
    options: &AnalysisOptions,
) -> Result<Vec<(Clip, ClipAnalysis)>, Error> {
    let mut out = Vec::new();
    for (clip, a) in model.clips.iter().zip(analyses) {
        if a.kind != ClipKind::Other || !take::is_take(clip) {
            continue;
        }
        for seg in take::find(model, clip, rig) {
            let cut = take::cut(clip, &seg, model)?;
            let mut analysis = analyse(model, &cut, rig, options)?;
            if analysis.kind == ClipKind::Cycle {
                if let Some(why) = take::disagreement(&seg, analysis.native_speed_mps) {
                    analysis.kind = ClipKind::Other;
                    analysis.reason = Some(why);
                }
            }
            out.push((cut, analysis));
        }
    }
    Ok(out)
}

/// Analyses every clip of a model.
pub fn analyse_all(
    model: &Model,
    rig: &Rig,
    options: &AnalysisOptions,
) -> Result<Vec<ClipAnalysis>, Error> {
    model
        .clips
        .iter()
        .map(|c| analyse(model, c, rig, options))
        .collect()
}
