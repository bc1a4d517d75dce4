//! Runs the per-leg steps in SPEC order and decides what the clip is: a
//! cycle (every leg steps, the clip loops within two frames of its own
//! motion ([`seam`]), its feet do not all rise and fall together
//! ([`footfalls`]: a jump is not a gait), it travels at least a fifth of
//! a leg per loop, and the legs agree on a direction of travel), a
//! grounded pose (every foot stays planted and the body is nearly
//! still), or something else, with the reason.

use super::{
    cycle, floor, footbase, footfalls,
    keytimes::{self, KeyTimeError},
    sampling::Samples,
    seam, stance, surge, AnalysisOptions, ClipAnalysis, ClipKind, LegCycle,
};
use crate::{math::flat, Clip, Rig};
use glam::Vec3;

/// A grounded pose may move any joint this far from its mean (× leg
/// length): breathing, weight shifts, a wagging tail; not a wave or a
/// punch.
const STILL_BODY: f32 = 0.3;
/// A cycle travels at least this far per loop (× leg length): a stride
/// shorter than a fifth of a leg is shuffling on the spot, whatever the
/// feet do.
const MIN_STRIDE: f32 = 0.2;
/// Each leg's direction must lie within this angle of the mean.
const DIRECTION_SPREAD_DEG: f32 = 45.0;
/// A cycle travels at least this far per loop (× mean foot length).
const MIN_TRAVEL: f32 = 0.1;

/// One leg's intermediate results.
struct LegWork {
    stance: usize,
    times: Result<keytimes::KeyTimes, KeyTimeError>,
    stance_position: Vec3,
    foot_direction: Vec3,
    base_travel: f32,
}

/// The largest body surge (× leg length) a clip is given; a clip asking
/// for more is carried this far (scaled down as a whole).
const MAX_SURGE: f32 = 0.25;

pub fn analyse_samples(
    clip: &Clip,
    rig: &Rig,
    samples: &Samples,
    options: &AnalysisOptions,
) -> ClipAnalysis {
    let first = on_own_floor(clip, rig, samples, options);
    if first.kind != ClipKind::Cycle {
        return first;
    }
    // The body's surge (see `surge`), measured on this analysis.
    let n = samples.n;
    let ground = -first.cycle_direction * first.cycle_distance_m / n as f32;
    let smooth = (samples.samples_per_key.round() as usize).max(n / 100);
    let mut offset = surge::surge(&first.curves, &first.legs, ground, smooth);
    let largest = offset.iter().map(|v| v.length()).fold(0.0f32, f32::max);
    // (NaN from a degenerate clip counts as no surge.)
    if largest.is_nan() || largest <= 1e-4 * samples.leg_length {
        return first;
    }
    let cap = MAX_SURGE * samples.leg_length;
    if largest > cap {
        offset.iter_mut().for_each(|v| *v *= cap / largest);
    }
    // The timing stays as the clip's own feet gave it (key times, stance
    // samples, cycle distance and direction); what the feet do relative
    // to the body is re-read from the carried markers.
    let mut out = first;
    for (i, o) in offset.iter().enumerate() {
        for c in &mut out.curves {
            c.heel[i] += *o;
            c.toe[i] += *o;
            c.base[i] += *o;
        }
    }
    for (l, c) in out.legs.iter_mut().zip(&out.curves) {
        let stance = (l.stance_time * n as f32).round() as usize % n;
        l.stance_position = flat(c.base[stance]) + Vec3::Y * rig.ground_height;
        l.slide = cycle::slide(&c.base, stance, l.liftoff_time, l.strike_time).0;
        l.trajectory = cycle::trajectory(
            &c.base,
            stance,
            flat(l.stance_position),
            out.cycle_direction,
            out.cycle_distance_m,
        );
    }
    out.surge = offset;
    out
}

/// A clip's floor within this (× leg length) of the rig's is the rig's:
/// re-reading the markers is for a clip that stands clearly elsewhere
/// (the Fox's Run, 0.048 under); a few millimetres move the key times of
/// a foot that only just clears the floor (the Fox's Walk, 0.004 under,
/// lost its hind right foot's lift) for nothing the surge does not
/// already carry.
const SAME_FLOOR: f32 = 0.01;

/// [`analyse_once`] on the markers read from the clip's own floor
/// ([`floor`]): measured on a first pass, the markers lowered by it and
/// analysed again (key times look at heights over the floor).
fn on_own_floor(
    clip: &Clip,
    rig: &Rig,
    samples: &Samples,
    options: &AnalysisOptions,
) -> ClipAnalysis {
    let first = analyse_once(clip, rig, samples, options);
    let Some(h) = floor::clip_floor(first.kind, &first.curves, &first.legs) else {
        return first;
    };
    if h.abs() <= SAME_FLOOR * samples.leg_length {
        return first;
    }
    let mut shifted = samples.clone();
    for c in &mut shifted.legs {
        for p in c.heel.iter_mut().chain(&mut c.toe) {
            p.y -= h;
        }
    }
    let again = analyse_once(clip, rig, &shifted, options);
    // A clip that is no longer a cycle or grounded pose from its own floor
    // (its feet only just touched) keeps the rig's.
    if again.kind != first.kind {
        return first;
    }
    ClipAnalysis {
        floor_m: h,
        ..again
    }
}

/// The per-leg steps in SPEC order and the decision, on the markers as
/// sampled.
fn analyse_once(
    clip: &Clip,
    rig: &Rig,
    samples: &Samples,
    options: &AnalysisOptions,
) -> ClipAnalysis {
    let n = samples.n;
    let mut curves = samples.legs.clone();
    let mut work = Vec::with_capacity(rig.legs.len());
    for (leg, c) in rig.legs.iter().zip(&mut curves) {
        let range = stance::height_range(&c.heel, &c.toe);
        let axis = stance::axis(&c.heel, &c.toe);
        let st = stance::stance_sample(&c.heel, &c.toe, &axis, range);
        let foot_direction =
            stance::foot_direction(c.heel[st], c.toe[st], leg.foot_length, axis.direction);
        c.balance = c
            .heel
            .iter()
            .zip(&c.toe)
            .map(|(h, t)| footbase::balance(*h, *t, leg.foot_length, options.balance_sharpness))
            .collect();
        c.base = (0..n)
            .map(|i| footbase::base(c.heel[i], c.toe[i], foot_direction, c.balance[i]))
            .collect();
        let heel_h: Vec<f32> = c.heel.iter().map(|p| p.y).collect();
        let toe_h: Vec<f32> = c.toe.iter().map(|p| p.y).collect();
        let times = keytimes::key_times(
            &heel_h,
            &toe_h,
            &c.base,
            st,
            &keytimes::Scales {
                range,
                leg_length: samples.leg_length,
                samples_per_key: samples.samples_per_key,
            },
            options,
        );
        let (lo, hi) = c.base.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
        work.push(LegWork {
            stance: st,
            times,
            stance_position: flat(c.base[st]) + Vec3::Y * rig.ground_height,
            foot_direction,
            base_travel: flat(hi - lo).length(),
        });
    }

    let scale = rig.legs.iter().map(|l| l.foot_length).sum::<f32>() / rig.legs.len() as f32;
    let mut out = ClipAnalysis {
        name: clip.name.clone(),
        kind: ClipKind::Other,
        reason: None,
        duration_s: samples.duration,
        samples: n,
        cycle_distance_m: 0.0,
        native_speed_mps: 0.0,
        cycle_direction: Vec3::ZERO,
        root_motion: samples.root_motion,
        reversed: false,
        legs: Vec::new(),
        curves,
        surge: Vec::new(),
        floor_m: 0.0,
        seam: (!samples.as_authored).then_some(samples.span),
        derived: None,
    };
    let other = |mut out: ClipAnalysis, reason: String| {
        out.kind = ClipKind::Other;
        out.reason = Some(reason);
        out
    };
    if samples.duration <= 0.0 {
        out.legs = grounded_legs(&work, n);
        return if samples.body_motion <= STILL_BODY * samples.leg_length {
            ClipAnalysis {
                kind: ClipKind::Grounded,
                ..out
            }
        } else {
            other(out, "a single pose that is not standing still".into())
        };
    }
    if let Some((i, _)) = work
        .iter()
        .enumerate()
        .find(|(_, w)| w.times == Err(KeyTimeError::NeverGrounded))
    {
        return other(
            out,
            format!("leg '{}' never touches the ground", rig.legs[i].name),
        );
    }
    let planted: Vec<bool> = work
        .iter()
        .map(|w| w.times == Err(KeyTimeError::NeverLifts))
        .collect();
    if planted.iter().all(|&p| p) {
        out.legs = grounded_legs(&work, n);
        let slid = work.iter().map(|w| w.base_travel).fold(0.0, f32::max);
        if slid > 0.5 * scale {
            return other(out, format!("the feet stay down but slide {slid:.3} m"));
        }
        if samples.body_motion > STILL_BODY * samples.leg_length {
            return other(
                out,
                format!(
                    "the feet stay planted but the body moves {:.3} m: an action, not an idle",
                    samples.body_motion
                ),
            );
        }
        out.kind = ClipKind::Grounded;
        return out;
    }
    if let Some(i) = planted.iter().position(|&p| p) {
        return other(
            out,
            format!(
                "leg '{}' never leaves the ground while the others step",
                rig.legs[i].name
            ),
        );
    }

    // Every leg steps: measure the cycle.
    let mut legs = Vec::with_capacity(work.len());
    for (w, c) in work.iter().zip(&out.curves) {
        let k = w.times.clone().expect("checked above");
        let (slide, _, _) = cycle::slide(&c.base, w.stance, k.liftoff, k.strike);
        let (distance, direction) =
            cycle::ground_motion(&c.base, w.stance, k.linear_start, k.linear_end);
        legs.push(LegCycle {
            stance_time: w.stance as f32 / n as f32,
            lift_time: k.lift,
            liftoff_time: k.liftoff,
            strike_time: k.strike,
            land_time: k.land,
            postlift_time: k.postlift,
            preland_time: k.preland,
            stance_position: w.stance_position,
            foot_direction: w.foot_direction,
            cycle_distance: distance,
            cycle_direction: direction,
            slide,
            trajectory: Vec::new(),
        });
    }
    let distance = legs.iter().map(|l| l.cycle_distance).sum::<f32>() / legs.len() as f32;
    let direction = legs
        .iter()
        .map(|l| l.cycle_direction)
        .sum::<Vec3>()
        .normalize_or_zero();
    for (l, (w, c)) in legs.iter_mut().zip(work.iter().zip(&out.curves)) {
        l.trajectory = cycle::trajectory(
            &c.base,
            w.stance,
            flat(w.stance_position),
            direction,
            distance,
        );
    }
    out.cycle_distance_m = distance;
    out.native_speed_mps = distance / samples.duration;
    out.cycle_direction = direction;
    out.legs = legs;

    if samples.loop_gap > seam::LOOP_FRAMES * samples.frame_motion {
        return other(
            out,
            format!(
                "does not loop: the last pose differs from the first by {:.3} m, more than {} frames' worth of the clip's own motion ({:.3} m per frame at most)",
                samples.loop_gap,
                seam::LOOP_FRAMES,
                samples.frame_motion
            ),
        );
    }
    if let Some(reason) = footfalls::not_a_gait(&out.curves) {
        return other(out, reason);
    }
    if distance < MIN_TRAVEL * scale || distance < MIN_STRIDE * samples.leg_length {
        return other(
            out,
            format!(
                "the feet lift but the character travels only {distance:.3} m per loop, {:.2} leg lengths (stepping on the spot)",
                distance / samples.leg_length.max(f32::MIN_POSITIVE)
            ),
        );
    }
    let cos_max = DIRECTION_SPREAD_DEG.to_radians().cos();
    if let Some((i, l)) = out
        .legs
        .iter()
        .enumerate()
        .find(|(_, l)| l.cycle_direction.dot(direction) < cos_max)
    {
        let angle = l
            .cycle_direction
            .dot(direction)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees();
        return other(
            out,
            format!(
                "leg '{}' travels {angle:.0}° away from the others",
                rig.legs[i].name
            ),
        );
    }
    out.kind = ClipKind::Cycle;
    out
}

/// Grounded clips have no cycle: direction zero, stance position only.
fn grounded_legs(work: &[LegWork], n: usize) -> Vec<LegCycle> {
    work.iter()
        .map(|w| LegCycle {
            stance_time: w.stance as f32 / n.max(1) as f32,
            lift_time: 0.0,
            liftoff_time: 0.0,
            strike_time: 1.0,
            land_time: 1.0,
            postlift_time: 0.0,
            preland_time: 1.0,
            stance_position: w.stance_position,
            foot_direction: w.foot_direction,
            cycle_distance: 0.0,
            cycle_direction: Vec3::ZERO,
            slide: Vec3::ZERO,
            trajectory: Vec::new(),
        })
        .collect()
}
