//! Each leg's gait this tick (SPEC 3): its key times blended over the
//! weighted cycles, the blended step shape, and the phase the leg is in.

use super::{
    locomotion::Locomotion,
    state::{LegPhase, LegView},
};
use crate::{analysis::ClipKind, step_path::sample_trajectory};
use glam::Vec3;

/// Key times of one leg blended over the weighted cycles (relative to
/// stance), plus what the stages need from the analyses.
pub(super) struct LegBlend {
    pub(super) lift: f32,
    pub(super) liftoff: f32,
    pub(super) strike: f32,
    pub(super) land: f32,
    pub(super) stance_offset: Vec3,
    pub(super) foot: Vec3,
    pub(super) cycling: bool,
}

/// Leg `leg`'s key times, stance offset and foot vector blended over the
/// clips by `weights` (the key times over the cycles only).
#[inline]
pub(super) fn leg_blend(loco: &Locomotion, weights: &[f32], leg: usize) -> LegBlend {
    let mut acc = [0.0f32; 4];
    let (mut offset, mut foot, mut total, mut all) = (Vec3::ZERO, Vec3::ZERO, 0.0f32, 0.0f32);
    for ((m, a), &w) in loco.motions.motions().iter().zip(&loco.played).zip(weights) {
        let Some(l) = a.legs.get(leg) else { continue };
        if w.is_nan() || w <= 0.0 {
            continue;
        }
        offset += l.stance_position * w;
        foot += l.foot_direction * w;
        all += w;
        if m.kind == ClipKind::Cycle {
            for (s, v) in
                acc.iter_mut()
                    .zip([l.lift_time, l.liftoff_time, l.strike_time, l.land_time])
            {
                *s += v * w;
            }
            total += w;
        }
    }
    let all = all.max(1e-6);
    let k = if total > 0.0 { 1.0 / total } else { 0.0 };
    LegBlend {
        lift: acc[0] * k,
        liftoff: acc[1] * k,
        strike: if total > 0.0 { acc[2] * k } else { 1.0 },
        land: if total > 0.0 { acc[3] * k } else { 1.0 },
        stance_offset: offset / all,
        foot: foot / all,
        cycling: total > 1e-3,
    }
}

/// The blended step shape of `leg` at cycle time `t`.
#[inline]
pub(super) fn trajectory(loco: &Locomotion, weights: &[f32], leg: usize, t: f32) -> Vec3 {
    let (mut p, mut total) = (Vec3::ZERO, 0.0);
    for ((m, a), &w) in loco.motions.motions().iter().zip(&loco.played).zip(weights) {
        if m.kind != ClipKind::Cycle || w.is_nan() || w <= 0.0 {
            continue;
        }
        if let Some(l) = a.legs.get(leg) {
            p += sample_trajectory(&l.trajectory, t) * w;
            total += w;
        }
    }
    if total > 0.0 {
        p / total
    } else {
        Vec3::ZERO
    }
}

/// The phase the key times put cycle time `t` in (a leg with no cycle
/// weight stands).
#[inline]
pub(super) fn phase_of(t: f32, b: &LegBlend) -> LegPhase {
    if !b.cycling || t < b.lift || t >= b.land {
        LegPhase::Planted
    } else if t < b.liftoff {
        LegPhase::Lifting
    } else if t < b.strike {
        LegPhase::Flight
    } else {
        LegPhase::Landing
    }
}

/// The phase a leg is in: parked legs stand, a foot released early from
/// its roll-off is already in flight, otherwise the key times say.
#[inline]
pub(super) fn leg_phase(view: &LegView, released: bool, t: f32, b: &LegBlend) -> LegPhase {
    match phase_of(t, b) {
        _ if view.parked => LegPhase::Planted,
        _ if released && may_let_go(t, b) => LegPhase::Flight,
        p => p,
    }
}

/// Whether a foot at cycle time `t` may let go of its footprint before
/// its liftoff when its leg cannot reach it: while it rolls off, or while
/// it is still planted but behind the body (after its stance time, before
/// it lifts; a fast climb walks the body out of reach of a foot before
/// the clip lifts it). Not before its stance: that foot is still ahead.
#[inline]
pub(super) fn may_let_go(t: f32, b: &LegBlend) -> bool {
    b.cycling && (phase_of(t, b) == LegPhase::Lifting || t < b.lift)
}
