//! The analysis as users see it: what `footfall analyze --json` prints and
//! what the server's analysis endpoint answers (one shape for both).

use super::{ClipAnalysis, ClipKind};
use crate::{units::Units, Error, Model, Rig};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The file's length unit: every `_m`/`_mps` figure below is in
    /// metres after its factor; `native_speed_file_units` is as written.
    pub units: Units,
    pub legs: Vec<LegReport>,
    /// Floor height of the clips (SPEC §0), metres.
    pub ground_height_m: f32,
    pub clips: Vec<ClipReport>,
    /// What the importer left out or assumed (the model's own warnings).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegReport {
    pub name: String,
    pub hip: String,
    pub ankle: String,
    pub toe: String,
    /// Where the IK chain ends; differs from `ankle` when the foot is a
    /// separate effector.
    pub chain_tip: String,
    pub chain: Vec<String>,
    pub separate_foot: bool,
    /// Along the chain at rest, hip to ankle.
    pub leg_length_m: f32,
    pub foot_length_m: f32,
    pub foot_width_m: f32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClipReport {
    pub name: String,
    pub kind: ClipKind,
    /// Why the clip is `other`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    pub duration_s: f32,
    pub cycle_distance_m: f32,
    pub native_speed_mps: f32,
    /// The native speed in the file's own units per second.
    pub native_speed_file_units: f32,
    pub cycle_direction: [f32; 3],
    /// Root displacement per loop that was removed (zero when in place).
    pub root_motion_m: [f32; 3],
    pub samples: usize,
    /// Where the loop lies in the clip when it is not the clip as
    /// authored (a dropped, held or offset key; `duration_s` is then the
    /// loop's period).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seam: Option<super::seam::LoopSpan>,
    /// Set when the analysis derived the clip (a standing pose for a model
    /// with none): how.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derived: Option<String>,
    pub legs: Vec<LegTimes>,
}

/// Times are cycle fractions relative to the leg's stance time, except
/// `stance_time` itself (a fraction of the clip).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegTimes {
    pub name: String,
    pub stance_time: f32,
    pub lift_time: f32,
    pub liftoff_time: f32,
    pub strike_time: f32,
    pub land_time: f32,
    pub postlift_time: f32,
    pub preland_time: f32,
    /// Metres, character space.
    pub stance_position: [f32; 3],
    pub cycle_distance_m: f32,
}

impl Report {
    /// The report of `clips`, with every length converted to metres by
    /// `units` (the analyses themselves stay in the model's units).
    pub fn new(
        model: &Model,
        rig: &Rig,
        clips: &[ClipAnalysis],
        units: &Units,
    ) -> Result<Self, Error> {
        let k = units.to_metres();
        let name = |j: u16| model.skeleton.joint(j).name.clone();
        let mut legs = Vec::with_capacity(rig.legs.len());
        for l in &rig.legs {
            let one = Rig {
                legs: vec![l.clone()],
                ground_height: rig.ground_height,
                groups: Vec::new(),
            };
            legs.push(LegReport {
                name: l.name.clone(),
                hip: name(l.hip),
                ankle: name(l.ankle),
                toe: name(l.toe),
                chain_tip: name(l.chain_tip),
                chain: l.chain.iter().map(|&j| name(j)).collect(),
                separate_foot: l.separate_foot(),
                leg_length_m: crate::units::leg_length(model, &one)? * k,
                foot_length_m: l.foot_length * k,
                foot_width_m: l.foot_width * k,
            });
        }
        Ok(Self {
            units: units.clone(),
            legs,
            ground_height_m: rig.ground_height * k,
            clips: clips.iter().map(|a| ClipReport::new(a, rig, k)).collect(),
            warnings: model.warnings.clone(),
        })
    }
}

impl ClipReport {
    /// `k`: metres per model unit.
    pub fn new(a: &ClipAnalysis, rig: &Rig, k: f32) -> Self {
        Self {
            name: a.name.clone(),
            kind: a.kind,
            reason: a.reason.clone(),
            duration_s: a.duration_s,
            cycle_distance_m: a.cycle_distance_m * k,
            native_speed_mps: a.native_speed_mps * k,
            native_speed_file_units: a.native_speed_mps,
            cycle_direction: a.cycle_direction.to_array(),
            root_motion_m: (a.root_motion * k).to_array(),
            samples: a.samples,
            seam: a.seam,
            derived: a.derived.clone(),
            legs: a
                .legs
                .iter()
                .zip(&rig.legs)
                .map(|(l, r)| LegTimes {
                    name: r.name.clone(),
                    stance_time: l.stance_time,
                    lift_time: l.lift_time,
                    liftoff_time: l.liftoff_time,
                    strike_time: l.strike_time,
                    land_time: l.land_time,
                    postlift_time: l.postlift_time,
                    preland_time: l.preland_time,
                    stance_position: (l.stance_position * k).to_array(),
                    cycle_distance_m: l.cycle_distance * k,
                })
                .collect(),
        }
    }

    /// The human form: one table for the clip.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let d = self.cycle_direction;
        let _ =
            writeln!(
            s,
            "{} — {:?}, {:.3} s, {:.3} m per cycle, {:.3} m/s, direction [{:.2}, {:.2}, {:.2}]{}",
            self.name,
            self.kind,
            self.duration_s,
            self.cycle_distance_m,
            self.native_speed_mps,
            d[0],
            d[1],
            d[2],
            self.reason.as_ref().map(|r| format!(" ({r})")).unwrap_or_default()
        );
        if let Some(how) = &self.derived {
            let _ = writeln!(s, "  derived: {how}");
        }
        if let Some(l) = &self.seam {
            let _ = writeln!(
                s,
                "  loop: {:.3} s to {:.3} s of the clip, played over {:.3} s",
                l.start_s, l.end_s, l.period_s
            );
        }
        if self.kind == ClipKind::Cycle {
            let _ = writeln!(
                s,
                "  {:<12} {:>7} {:>7} {:>8} {:>8} {:>7} {:>9} {:>8} {:>8}",
                "leg",
                "stance",
                "lift",
                "liftoff",
                "postlift",
                "preland",
                "strike",
                "land",
                "dist m"
            );
            for l in &self.legs {
                let _ = writeln!(
                    s,
                    "  {:<12} {:>7.3} {:>7.3} {:>8.3} {:>8.3} {:>7.3} {:>9.3} {:>8.3} {:>8.3}",
                    l.name,
                    l.stance_time,
                    l.lift_time,
                    l.liftoff_time,
                    l.postlift_time,
                    l.preland_time,
                    l.strike_time,
                    l.land_time,
                    l.cycle_distance_m
                );
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loop_that_is_not_the_clip_is_shown() {
        let mut c = ClipReport {
            name: "walk".into(),
            kind: ClipKind::Cycle,
            reason: None,
            duration_s: 1.0,
            cycle_distance_m: 1.4,
            native_speed_mps: 1.4,
            native_speed_file_units: 1.4,
            cycle_direction: [0.0, 0.0, 1.0],
            root_motion_m: [0.0; 3],
            samples: 200,
            seam: None,
            derived: None,
            legs: Vec::new(),
        };
        assert!(!c.to_text().contains("loop:"));
        c.seam = Some(super::super::seam::LoopSpan {
            start_s: 0.0,
            end_s: 0.9667,
            period_s: 1.0,
        });
        let text = c.to_text();
        assert!(
            text.contains("loop: 0.000 s to 0.967 s of the clip, played over 1.000 s"),
            "{text}"
        );
    }
}
