//! The clips of one motion group as blend samples (SPEC 1, 2.11, 3.1,
//! 3.3): every cycle at its native velocity, optionally every cycle played
//! backwards at the negated velocity, and the grounded pose at the origin,
//! with the phase offsets that synchronise the cycles. Later stages ask it
//! "which weights for this velocity?" and "what cycle timing do these
//! weights make?".

use super::cycle_rules::NativeCycle;
use super::interpolate::PolarGradientBands;
use super::sync::phase_offsets;
use crate::analysis::{cycle, ClipAnalysis, ClipKind};
use crate::math::{cyclic, flat};
use crate::Error;
use glam::Vec3;
use std::f32::consts::TAU;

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
}

/// Blend samples of a motion group with their interpolation.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionSet {
    motions: Vec<BlendMotion>,
    bands: PolarGradientBands,
    grounded: Option<usize>,
}

impl MotionSet {
    /// Collects the cycles of `analyses` (and, when `backwards`, each one
    /// reversed), plus the first grounded clip, in that order: all
    /// forward cycles in clip order, then their reversed versions, then
    /// the grounded pose. Clips of kind [`ClipKind::Other`] and further
    /// grounded clips are left out (a group has at most one grounded
    /// clip). Fails with [`Error::Invalid`] when there is no cycle or a
    /// velocity or stance time is not finite.
    pub fn new(analyses: &[ClipAnalysis], backwards: bool) -> Result<Self, Error> {
        let mut motions = Vec::new();
        let entry = |clip: usize, a: &ClipAnalysis, reversed: bool| BlendMotion {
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
        };
        for (k, a) in analyses.iter().enumerate() {
            if a.kind == ClipKind::Cycle {
                motions.push(entry(k, a, a.reversed));
            }
        }
        if motions.is_empty() {
            return Err(Error::invalid(
                "a motion set needs at least one cycle (walk or run loop)",
            ));
        }
        if backwards {
            for (k, a) in analyses.iter().enumerate() {
                if a.kind == ClipKind::Cycle {
                    motions.push(entry(k, &cycle::reversed(a), !a.reversed));
                }
            }
        }
        let cycles = motions.len();
        let grounded = analyses
            .iter()
            .position(|a| a.kind == ClipKind::Grounded)
            .map(|k| {
                motions.push(entry(k, &analyses[k], false));
                motions.len() - 1
            });

        let stance: Vec<&[f32]> = motions[..cycles]
            .iter()
            .map(|m| m.stance_times.as_slice())
            .collect();
        let offsets = phase_offsets(&stance)?;
        for (m, o) in motions.iter_mut().zip(offsets) {
            m.phase_offset = o;
        }
        let samples: Vec<Vec3> = motions.iter().map(|m| m.velocity).collect();
        let bands = PolarGradientBands::new(&samples)?;
        Ok(Self {
            motions,
            bands,
            grounded,
        })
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

    /// Index of the grounded pose among [`motions`](Self::motions).
    pub fn grounded(&self) -> Option<usize> {
        self.grounded
    }

    /// Blend weights for a character-space velocity (its height is
    /// ignored), one per motion, summing to 1 (SPEC 3.1). A velocity that
    /// is not finite puts all weight on the slowest motion: the grounded
    /// pose when there is one. Fails only when `out` has the wrong length.
    pub fn weights(&self, velocity: Vec3, out: &mut [f32]) -> Result<(), Error> {
        self.bands.weights(flat(velocity), out)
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
