//! The clips of a character as blend samples, in motion groups (SPEC 1,
//! 2.11, 3.1, 3.3): every cycle at its native velocity, optionally every
//! cycle played backwards at the negated velocity, and a grounded pose at
//! the origin, with the phase offsets that synchronise all the cycles.
//! Later stages ask it "which weights for this velocity?" and "what cycle
//! timing do these weights make?".
//!
//! A *motion group* is a named set of cycles with distinct velocities plus
//! at most one grounded clip — a style: walking, sneaking, limping. The
//! game sets each group's weight; inside a group the velocity sets the
//! weights (polar gradient band interpolation over that group's samples
//! only), and a motion's final weight is its group's share times its
//! weight inside the group. All cycles of all groups share one clock, so
//! fading from one style to another keeps the feet in step. Without
//! groups every cycle and the first grounded clip form one group.

use super::cycle_rules::NativeCycle;
use super::interpolate::PolarGradientBands;
use super::sync::phase_offsets;
use crate::analysis::{cycle, ClipAnalysis, ClipKind};
use crate::math::{cyclic, flat};
use crate::Error;
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::f32::consts::TAU;
use std::ops::Range;

/// One blend sample: a clip, played forwards or backwards, or the grounded
/// pose.
#[derive(Clone, Debug, PartialEq)]
pub struct BlendMotion {
    /// Index of the clip in the analyses the set was built from.
    pub clip: usize,
    /// The clip played backwards (its analysis derived by
    /// [`cycle::reversed`]).
    pub reversed: bool,
    /// [`ClipKind::Cycle`] or [`ClipKind::Grounded`].
    pub kind: ClipKind,
    /// Native velocity on the ground (character space, y = 0); zero for the
    /// grounded pose.
    pub velocity: Vec3,
    pub duration_s: f32,
    pub speed_mps: f32,
    /// Per leg, as played (mirrored when reversed), fraction of the clip.
    pub stance_times: Vec<f32>,
    /// Shared normalised time `t` shows this clip at `cyclic(t + offset)`
    /// (SPEC 3.3); 0 for the grounded pose.
    pub phase_offset: f32,
    /// Index of its group in [`MotionSet::groups`].
    pub group: usize,
}

/// A motion group as a user names it (a rig file's `groups`, or the
/// API): its name and its clips by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroupSpec {
    pub name: String,
    /// Cycles with distinct velocities and at most one grounded clip.
    pub clips: Vec<String>,
}

/// One group of a [`MotionSet`]: its motions are the contiguous range
/// `range` of [`MotionSet::motions`].
#[derive(Clone, Debug, PartialEq)]
pub struct MotionGroup {
    pub name: String,
    pub range: Range<usize>,
    /// Index (into the set's motions) of its grounded pose.
    pub grounded: Option<usize>,
    bands: PolarGradientBands,
}

/// Blend samples of all motion groups with their interpolation.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionSet {
    motions: Vec<BlendMotion>,
    groups: Vec<MotionGroup>,
}

/// The name of the one group a set without explicit groups has.
pub const DEFAULT_GROUP: &str = "default";

impl MotionSet {
    /// One group of every cycle of `analyses` (and, when `backwards`, each
    /// one reversed), plus the first grounded clip, in that order: all
    /// forward cycles in clip order, then their reversed versions, then
    /// the grounded pose. Clips of kind [`ClipKind::Other`] and further
    /// grounded clips are left out (a group has at most one grounded
    /// clip). Fails with [`Error::Invalid`] when there is no cycle or a
    /// velocity or stance time is not finite.
    pub fn new(analyses: &[ClipAnalysis], backwards: bool) -> Result<Self, Error> {
        let cycles: Vec<usize> = (0..analyses.len())
            .filter(|&k| analyses[k].kind == ClipKind::Cycle)
            .collect();
        if cycles.is_empty() {
            return Err(Error::invalid(
                "a motion set needs at least one cycle (walk or run loop)",
            ));
        }
        let grounded = analyses.iter().position(|a| a.kind == ClipKind::Grounded);
        Self::build(
            analyses,
            &[(DEFAULT_GROUP.to_owned(), cycles, grounded)],
            backwards,
        )
    }

    /// The groups `specs` (clips named as in `analyses`), each laid out as
    /// [`MotionSet::new`] lays out its one group, one group after the
    /// other. An empty `specs` is [`MotionSet::new`]. Fails on an unknown
    /// clip, a clip that is neither a cycle nor grounded, a group without
    /// a cycle or with two grounded clips, or two groups of one name.
    pub fn grouped(
        analyses: &[ClipAnalysis],
        specs: &[GroupSpec],
        backwards: bool,
    ) -> Result<Self, Error> {
        if specs.is_empty() {
            return Self::new(analyses, backwards);
        }
        let mut groups = Vec::with_capacity(specs.len());
        for (g, spec) in specs.iter().enumerate() {
            if specs[..g].iter().any(|o| o.name == spec.name) {
                return Err(Error::invalid(format!(
                    "two motion groups are named '{}'",
                    spec.name
                )));
            }
            let (mut cycles, mut grounded) = (Vec::new(), None);
            for name in &spec.clips {
                let k = analyses
                    .iter()
                    .position(|a| &a.name == name)
                    .ok_or_else(|| {
                        let known: Vec<&str> = analyses.iter().map(|a| a.name.as_str()).collect();
                        Error::invalid(format!(
                            "motion group '{}': no clip named '{name}' (the clips: {})",
                            spec.name,
                            known.join(", ")
                        ))
                    })?;
                match analyses[k].kind {
                    ClipKind::Cycle => cycles.push(k),
                    ClipKind::Grounded if grounded.is_none() => grounded = Some(k),
                    ClipKind::Grounded => {
                        return Err(Error::invalid(format!(
                            "motion group '{}' has two grounded clips ('{}' and '{name}'); a group has at most one",
                            spec.name, analyses[grounded.unwrap_or(k)].name
                        )))
                    }
                    ClipKind::Other => {
                        return Err(Error::invalid(format!(
                            "motion group '{}': clip '{name}' is neither a walk/run cycle nor grounded{}",
                            spec.name,
                            analyses[k]
                                .reason
                                .as_ref()
                                .map(|r| format!(" ({r})"))
                                .unwrap_or_default()
                        )))
                    }
                }
            }
            if cycles.is_empty() {
                return Err(Error::invalid(format!(
                    "motion group '{}' has no walk or run cycle",
                    spec.name
                )));
            }
            groups.push((spec.name.clone(), cycles, grounded));
        }
        Self::build(analyses, &groups, backwards)
    }

    fn build(
        analyses: &[ClipAnalysis],
        groups: &[(String, Vec<usize>, Option<usize>)],
        backwards: bool,
    ) -> Result<Self, Error> {
        let entry = |clip: usize, a: &ClipAnalysis, reversed: bool, group: usize| BlendMotion {
            clip,
            reversed,
            kind: a.kind,
            velocity: if a.kind == ClipKind::Cycle {
                flat(a.native_velocity())
            } else {
                Vec3::ZERO
            },
            duration_s: a.duration_s,
            speed_mps: if a.kind == ClipKind::Cycle {
                a.native_speed_mps
            } else {
                0.0
            },
            stance_times: a.legs.iter().map(|l| l.stance_time).collect(),
            phase_offset: 0.0,
            group,
        };
        let mut motions = Vec::new();
        let mut laid = Vec::with_capacity(groups.len());
        for (g, (name, cycles, grounded)) in groups.iter().enumerate() {
            let start = motions.len();
            for &k in cycles {
                let a = &analyses[k];
                motions.push(entry(k, a, a.reversed, g));
            }
            if backwards {
                for &k in cycles {
                    let a = &analyses[k];
                    motions.push(entry(k, &cycle::reversed(a), !a.reversed, g));
                }
            }
            let grounded = grounded.map(|k| {
                motions.push(entry(k, &analyses[k], false, g));
                motions.len() - 1
            });
            laid.push((name.clone(), start..motions.len(), grounded));
        }
        // One clock for every cycle of every group.
        let cycles: Vec<usize> = (0..motions.len())
            .filter(|&i| motions[i].kind == ClipKind::Cycle)
            .collect();
        let stance: Vec<&[f32]> = cycles
            .iter()
            .map(|&i| motions[i].stance_times.as_slice())
            .collect();
        let offsets = phase_offsets(&stance)?;
        for (&i, o) in cycles.iter().zip(offsets) {
            motions[i].phase_offset = o;
        }
        let groups = laid
            .into_iter()
            .map(|(name, range, grounded)| {
                let samples: Vec<Vec3> =
                    motions[range.clone()].iter().map(|m| m.velocity).collect();
                Ok(MotionGroup {
                    name,
                    range,
                    grounded,
                    bands: PolarGradientBands::new(&samples)?,
                })
            })
            .collect::<Result<Vec<_>, Error>>()?;
        Ok(Self { motions, groups })
    }

    /// The blend samples, in the order weights come in.
    pub fn motions(&self) -> &[BlendMotion] {
        &self.motions
    }

    pub fn len(&self) -> usize {
        self.motions.len()
    }

    /// Always false: a set has at least one cycle.
    pub fn is_empty(&self) -> bool {
        self.motions.is_empty()
    }

    /// The motion groups, in order.
    pub fn groups(&self) -> &[MotionGroup] {
        &self.groups
    }

    /// Index of a group by name.
    pub fn group(&self, name: &str) -> Option<usize> {
        self.groups.iter().position(|g| g.name == name)
    }

    /// Index of the first group's grounded pose among
    /// [`motions`](Self::motions): where a character starts.
    pub fn grounded(&self) -> Option<usize> {
        self.groups.first().and_then(|g| g.grounded)
    }

    /// Blend weights for a character-space velocity (its height is
    /// ignored), one per motion, summing to 1 (SPEC 3.1), with the groups
    /// weighted by `group_weights` (one per group, any scale; negative or
    /// not finite counts as 0, missing as 0; all 0 means the first group
    /// alone). A velocity that is not finite puts each group's weight on
    /// its slowest motion: the grounded pose when it has one. Fails only
    /// when `out` has the wrong length. Allocates nothing.
    pub fn weights(
        &self,
        velocity: Vec3,
        group_weights: &[f32],
        out: &mut [f32],
    ) -> Result<(), Error> {
        if out.len() != self.motions.len() {
            return Err(Error::invalid(format!(
                "blend weights: the output has {} slots for {} motions",
                out.len(),
                self.motions.len()
            )));
        }
        let share = |g: usize| {
            group_weights
                .get(g)
                .copied()
                .filter(|w| w.is_finite() && *w > 0.0)
                .unwrap_or(0.0)
        };
        let mut total: f32 = (0..self.groups.len()).map(share).sum();
        let first_only = !(total > 0.0 && total.is_finite());
        if first_only {
            total = 1.0;
        }
        let v = flat(velocity);
        for (g, group) in self.groups.iter().enumerate() {
            let w = if first_only {
                if g == 0 {
                    1.0
                } else {
                    0.0
                }
            } else {
                share(g) / total
            };
            let slots = &mut out[group.range.clone()];
            if w > 0.0 {
                group.bands.weights(v, slots)?;
                if w != 1.0 {
                    slots.iter_mut().for_each(|x| *x *= w);
                }
            } else {
                slots.fill(0.0);
            }
        }
        Ok(())
    }

    /// Leg `leg`'s stance time on the shared clock for `weights` (one per
    /// motion): each cycle's `stance − phase_offset`, averaged on the circle
    /// by weight (SPEC 3.3, 3.4). The grounded pose has no stance time and
    /// is left out. `None` when no cycle with that leg has weight, or their
    /// stance times cancel out. Allocates nothing.
    pub fn leg_stance_time(&self, weights: &[f32], leg: usize) -> Option<f32> {
        let (mut x, mut y, mut total) = (0.0f32, 0.0f32, 0.0f32);
        for (m, w) in self.motions.iter().zip(weights) {
            let Some(s) = m.stance_times.get(leg) else {
                continue;
            };
            if m.kind != ClipKind::Cycle || !w.is_finite() || *w <= 0.0 {
                continue;
            }
            let a = (s - m.phase_offset) * TAU;
            x += w * a.cos();
            y += w * a.sin();
            total += w;
        }
        let length = x.hypot(y);
        if !(total > 0.0 && total.is_finite()) || length.is_nan() || length <= 1.0e-6 * total {
            return None;
        }
        Some(cyclic(y.atan2(x) / TAU))
    }

    /// The blended native cycle timing for `weights` (one per motion), the
    /// input of [`CycleRules`](super::CycleRules): the grounded pose's
    /// share is left out. Allocates nothing.
    pub fn native_cycle(&self, weights: &[f32]) -> NativeCycle {
        NativeCycle::blend_iter(
            self.motions
                .iter()
                .zip(weights)
                .filter(|(m, _)| m.kind == ClipKind::Cycle)
                .map(|(m, w)| (*w, m.duration_s, m.speed_mps)),
        )
    }
}
