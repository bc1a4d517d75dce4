//! The flight-path debug view: for each leg in flight, the path its foot
//! takes from the footprint it left to the next one, as the solver's step
//! path shapes it (SPEC 4.3), from what the wire carries (the leg's cycle
//! time, its footprint and next footprint, the blend weights) and the
//! model's analysed clips. The solver's extra lift over obstacles found
//! by its per-tick probe is not on the wire and not shown.

use footfall::{
    analysis::{ClipKind, LegCycle},
    solver::{LegPhase, Locomotion},
    step_path::{flight_point, sample_trajectory, FlightEnds},
    wire::CharacterFrame,
};
use glam::Vec3;

/// Points drawn along each path.
pub const POINTS: usize = 12;

/// `leg`'s analyses in the cycles that weigh (as the solver blends key
/// times and step shapes: over the cycles only), with their weights.
fn weighted_cycles<'a>(
    loco: &'a Locomotion,
    weights: &'a [f32],
    leg: usize,
) -> impl Iterator<Item = (&'a LegCycle, f32)> + 'a {
    loco.motions
        .motions()
        .iter()
        .zip(&loco.played)
        .zip(weights)
        .filter(|((m, _), w)| m.kind == ClipKind::Cycle && **w > 0.0)
        .filter_map(move |((_, a), &w)| Some((a.legs.get(leg)?, w)))
}

/// A leg's liftoff and strike times (relative to stance), blended over the
/// weighted cycles; `None` when no cycle has weight (the character stands).
pub fn flight_window(loco: &Locomotion, weights: &[f32], leg: usize) -> Option<(f32, f32)> {
    let (mut liftoff, mut strike, mut total) = (0.0, 0.0, 0.0);
    for (l, w) in weighted_cycles(loco, weights, leg) {
        liftoff += l.liftoff_time * w;
        strike += l.strike_time * w;
        total += w;
    }
    (total > 1e-3).then(|| (liftoff / total, strike / total))
}

/// The blended step shape of `leg` at cycle time `t`.
fn shape(loco: &Locomotion, weights: &[f32], leg: usize, t: f32) -> Vec3 {
    let (sum, total) = weighted_cycles(loco, weights, leg)
        .fold((Vec3::ZERO, 0.0), |(p, n), (l, w)| {
            (p + sample_trajectory(&l.trajectory, t) * w, n + w)
        });
    if total > 0.0 {
        sum / total
    } else {
        Vec3::ZERO
    }
}

/// One leg's flight: the path (`out`, evenly in flight progress from
/// liftoff to strike) and the progress now, `[0, 1]`. `None`, writing
/// nothing, when the leg is not in flight.
pub fn path(
    loco: &Locomotion,
    state: &CharacterFrame,
    leg: usize,
    out: &mut [Vec3],
) -> Option<f32> {
    let l = state.legs.get(leg)?;
    if l.phase != LegPhase::Flight || out.is_empty() {
        return None;
    }
    let (liftoff, strike) = flight_window(loco, &state.weights, leg)?;
    let up = state.root_orientation * Vec3::Y;
    let (from, to) = (&l.footprint, &l.next);
    let ends = FlightEnds {
        from: from.heel,
        from_normal: from.normal,
        to: to.heel,
        to_normal: to.normal,
    };
    // Evenly in progress s; one point is the landing.
    let step = 1.0 / out.len().saturating_sub(1).max(1) as f32;
    let last = out.len() - 1;
    for (k, p) in out.iter_mut().enumerate() {
        let s = if last == 0 { 1.0 } else { k as f32 * step };
        let t = liftoff + s * (strike - liftoff);
        *p = flight_point(&ends, up, shape(loco, &state.weights, leg, t), s);
    }
    Some(((l.cycle - liftoff) / (strike - liftoff).max(1e-4)).clamp(0.0, 1.0))
}

/// Every flight path of a character: the points of all legs in flight
/// (appended to `out`); returns how many legs were in flight.
pub fn paths(loco: &Locomotion, state: &CharacterFrame, out: &mut Vec<Vec3>) -> usize {
    let mut buf = [Vec3::ZERO; POINTS];
    let mut legs = 0;
    for leg in 0..state.legs.len() {
        if path(loco, state, leg, &mut buf).is_some() {
            out.extend_from_slice(&buf);
            legs += 1;
        }
    }
    legs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{controls::Keys, offline::Offline};

    /// A biped walking in the demo world: the path derived from its wire
    /// state is the solver's own step path (the library's
    /// `solver::flight_path` on the character itself), it starts at the
    /// footprint left and ends at the next one, and lifts off the ground
    /// in between.
    #[test]
    fn the_wire_flight_path_is_the_solvers_step_path() {
        let mut o = Offline::new().unwrap();
        let loco = o.world.models()[o.world.agent(o.player).unwrap().model].clone();
        let mut keys = Keys::default();
        keys.set("KeyW", true);
        let mut checked = 0;
        for _ in 0..240 {
            let input = keys.input(o.player_orientation(), o.player_speed);
            o.set_input(input).unwrap();
            o.advance(1.0 / 60.0);
            let a = o.world.agent(o.player).unwrap();
            let state = CharacterFrame::capture(&a.character);
            for leg in 0..state.legs.len() {
                let mut ours = [Vec3::ZERO; POINTS];
                let mut theirs = [Vec3::ZERO; POINTS];
                let s = path(&loco, &state, leg, &mut ours);
                let solver = footfall::solver::flight_path(&loco, &a.character, leg, &mut theirs);
                assert_eq!(s.is_some(), solver, "leg {leg}: in flight or not");
                let Some(s) = s else { continue };
                assert!((0.0..=1.0).contains(&s));
                let l = &state.legs[leg];
                if a.character.legs[leg].previous.heel != l.footprint.heel {
                    continue; // a late step: the solver starts elsewhere
                }
                for (p, q) in ours.iter().zip(&theirs) {
                    assert!((*p - *q).length() < 1e-3, "leg {leg}: {p} vs {q}");
                }
                assert!((ours[0] - l.footprint.heel).length() < 0.05, "{}", ours[0]);
                assert!((ours[POINTS - 1] - l.next.heel).length() < 0.05);
                let top = ours.iter().map(|p| p.y).fold(f32::MIN, f32::max);
                assert!(top > l.footprint.heel.y.max(l.next.heel.y) + 0.01, "{top}");
                checked += 1;
            }
        }
        assert!(checked > 20, "only {checked} flights checked");
        // Standing: no cycle weighs, no path.
        let standing = CharacterFrame::capture(&o.world.agent(o.player).unwrap().character);
        let mut out = Vec::new();
        let mut still = standing.clone();
        for l in &mut still.legs {
            l.phase = LegPhase::Planted;
        }
        assert_eq!(paths(&loco, &still, &mut out), 0);
        assert!(out.is_empty());
    }
}
