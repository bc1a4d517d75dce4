//! One solver tick, in SPEC order:
//! 1. blend weights from the velocity (3.1, 3.4),
//! 2. cycle duration and the shared clock (3.2, 3.3),
//! 3. the animated pose: every weighted clip sampled and blended, the body
//!    carried by the cycles' surge (`analysis::surge`),
//! 4. per leg: its cycle time and phase, the next footprint predicted and
//!    grounded while the foot is up (4.1, 4.2), the planted footprint kept
//!    (a rolling foot its leg could not reach lets go early), the foot
//!    base's target on the footprint or along the step path (4.3),
//! 5. the body hugging the ground and leaning (4.7),
//! 6. hips lowered where a leg cannot reach (4.5),
//! 7. leg IK with the foot turned to the ground, within the caps (4.4, 4.5);
//!    a rolling foot the displacement cap would hold back lets go at once.
//!
//! Deterministic: a pure function of (state, input, ground). Allocates
//! nothing: every buffer lives in [`Character`].

use super::{blend_pose::blend, locomotion::Locomotion, state::*};
use crate::{
    analysis::ClipKind,
    blend::Motion as BlendMotionInput,
    body::{ground_normal, hug_rotation, lean_rotation},
    footstep::{ground_footprint, predict_footprint, Grounding, GroundingParams, LegReach, Motion},
    ik::{
        cap_displacement, hip_lowering, pitch_out_of_floor, solve_chain, solve_two_bone_sided,
        Reach, TwoBone,
    },
    math::{cyclic, cyclic_forward},
    step_path::{
        bounded_reach, clearance, descent_drop, flight_point, sample_trajectory, FlightEnds,
        FootInFlight,
    },
    terrain::{Ground, Ray},
};
use glam::{Affine3A, Quat, Vec3};

/// Most seconds one tick may advance: a hitch is not allowed to teleport
/// the gait.
const MAX_DT: f32 = 0.25;
/// A parked leg steps anyway when its footprint would turn more than this
/// (radians): turning on the spot needs steps even when they are short.
const PARK_MAX_TURN: f32 = 0.26;
/// A solved leg tip this far (leg lengths) from its target has failed to
/// reach it (0.2 %: 1.8 mm on a 0.9 m leg).
const REACH_TOLERANCE: f32 = 0.002;
/// Most the ground guard raises a foot, in leg lengths.
const GUARD_MAX: f32 = 0.1;
/// Time constant (s) of the climb the cadence follows.
const CLIMB_SMOOTHING: f32 = 0.5;
/// Most height (leg lengths) a cycle may climb or descend on a slope.
const MAX_RISE: f32 = 0.45;
/// Fastest cadence the sideways rule may ask for, as a fraction of the
/// native cycle duration.
const MIN_CYCLE_FRACTION: f32 = 0.4;
/// Footprints must spread this far (RMS, leg lengths) along the travel for
/// their slope to count in full for the climb lean.
const CLIMB_SPREAD: f32 = 0.2;
/// A parked leg may start a late step only with at least this much of its
/// cycle left before strike.
const LATE_STEP_MIN: f32 = 0.15;
/// Least clearance of a foot in flight over the ground, in leg lengths.
const FLIGHT_MARGIN: f32 = 0.01;
/// Fraction of a flight over which the foot's turn out of the clip's
/// floor grows to the whole turn after liftoff (from nothing, or from
/// `ROLL_PITCH_KEPT` for a foot that rolled off) and fades out before the
/// strike, so the foot does not flip as it leaves or meets the ground.
const PITCH_FADE: f32 = 0.05;
/// Fraction of a roll-off (lift → liftoff), at its end, over which the
/// foot's turn out of the clip's floor fades out, to `ROLL_PITCH_KEPT`.
const ROLL_PITCH_FADE: f32 = 0.5;
/// The share of the foot's turn out of the clip's floor kept through
/// liftoff: the roll's turn fades to it and the swing's grows from it.
/// Faded out to nothing there, a toe still under the clip's floor raised
/// the whole foot round liftoff and bent a nearly straight knee
/// (RobotExpressive's flat_native: fidelity 1.22° → 1.14° and pop 13.3° →
/// 9.1° at 0.3; at 0.1/0.2/0.4/0.5/0.75/1 fidelity 1.19/1.16/1.14/1.15/
/// 1.26/1.44°, pop 11.6/9.8/10.3/11.5/14.6/17.7°).
const ROLL_PITCH_KEPT: f32 = 0.3;
/// Time constant (s) with which lowered hips come back up.
const LOWERING_RELAX: f32 = 0.15;
/// A leg may not straighten beyond this fraction of its length.
const MAX_EXTENSION: f32 = 0.999;
/// Fastest a knee moves (leg lengths per second) turning round to the
/// side the clip bends it (`ik::two_bone::KneeSide`).
const KNEE_SWING_SPEED: f32 = 6.0;

/// Key times of one leg blended over the weighted cycles (relative to
/// stance), plus what the stages need from the analyses.
struct LegBlend {
    lift: f32,
    liftoff: f32,
    strike: f32,
    land: f32,
    stance_offset: Vec3,
    foot: Vec3,
    cycling: bool,
}

fn leg_blend(loco: &Locomotion, weights: &[f32], leg: usize) -> LegBlend {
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
fn trajectory(loco: &Locomotion, weights: &[f32], leg: usize, t: f32) -> Vec3 {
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

fn phase_of(t: f32, b: &LegBlend) -> LegPhase {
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

/// How deep (along `up`, ≥ 0) the deeper of a foot's two ends lies below
/// the ground found within `probe` above or below it: how far the foot
/// must rise to stand on it.
fn depth_below_ground(ground: &dyn Ground, ends: [Vec3; 2], up: Vec3, probe: f32) -> f32 {
    ends.iter()
        .filter_map(|&p| {
            let hit = ground.raycast(&Ray::new(p + up * probe, -up, 2.0 * probe))?;
            Some((hit.point - p).dot(up))
        })
        .fold(0.0, f32::max)
}

/// The phase a leg is in: parked legs stand, a foot released early from
/// its roll-off is already in flight, otherwise the key times say.
fn leg_phase(view: &LegView, released: bool, t: f32, b: &LegBlend) -> LegPhase {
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
fn may_let_go(t: f32, b: &LegBlend) -> bool {
    b.cycling && (phase_of(t, b) == LegPhase::Lifting || t < b.lift)
}

/// One tick's input made safe: non-finite values replaced (by the last
/// position, identity, zero), `dt` clamped to `[0, MAX_DT]`.
struct Frame {
    dt: f32,
    position: Vec3,
    orientation: Quat,
    velocity: Vec3,
    angular: f32,
    up: Vec3,
    /// Velocity in the ground plane (up component removed).
    flat_v: Vec3,
    /// Change of `flat_v` per second since the last tick.
    accel: Vec3,
}

fn frame(ch: &mut Character, input: &Input) -> Frame {
    let dt = if input.dt.is_finite() {
        input.dt.clamp(0.0, MAX_DT)
    } else {
        0.0
    };
    let orientation = if input.orientation.is_finite() && input.orientation.length_squared() > 1e-6
    {
        input.orientation.normalize()
    } else {
        Quat::IDENTITY
    };
    let position = if input.position.is_finite() {
        input.position
    } else {
        ch.root_position
    };
    let velocity = if input.velocity.is_finite() {
        input.velocity
    } else {
        Vec3::ZERO
    };
    let angular = if input.angular_speed.is_finite() {
        input.angular_speed
    } else {
        0.0
    };
    let up = orientation * Vec3::Y;
    let flat_v = velocity - up * velocity.dot(up);
    let accel = if dt > 0.0 && ch.started {
        (flat_v - ch.last_velocity) / dt
    } else {
        Vec3::ZERO
    };
    ch.last_velocity = flat_v;
    Frame {
        dt,
        position,
        orientation,
        velocity,
        angular,
        up,
        flat_v,
        accel,
    }
}

/// Steps 1–2: blend weights from the velocity, then the cycle duration.
fn weights_and_duration(loco: &Locomotion, ch: &mut Character, f: &Frame) {
    let local_v = f.orientation.inverse() * f.velocity;
    if loco
        .motions
        .weights(local_v, &ch.group_weights, &mut ch.target)
        .is_ok()
    {
        if ch.started {
            ch.smoother.update(&ch.target, f.dt);
        } else {
            ch.smoother.reset(&ch.target);
        }
    }
    ch.weights.copy_from_slice(ch.smoother.weights());
    let native = loco.motions.native_cycle(&ch.weights);
    // The rules read speeds in a frame whose up is +Y: the character's
    // (on a planet's side, world +Y is not up, and the world vectors'
    // horizontal parts would miss most of the speed).
    let to_char = f.orientation.inverse();
    let motion_in =
        BlendMotionInput::from_vectors(to_char * f.flat_v, Vec3::Y * f.angular, to_char * f.accel);
    ch.cycle_duration = loco.rules.cycle_duration(native, motion_in);
    // Up a steep slope the legs cannot rise a whole level stride's
    // height in one step: the cadence rises so that the height gained per
    // cycle stays within what a leg can take. Not going down: there the
    // front foot reaches down and the hips follow (SPEC 4.5), while
    // shorter strides would leave the animation's full-length ones far
    // from their footprints (RobotExpressive's 2-leg steps down 20°: the
    // IK displacement cap held its feet 0.15–0.3 leg lengths short).
    let floor = MIN_CYCLE_FRACTION / native.frequency_hz;
    let rise = f.flat_v.length() * ch.climb.max(0.0);
    cap_cadence(
        &mut ch.cycle_duration,
        MAX_RISE * loco.leg_length,
        rise,
        floor,
    );
    // Sideways the legs cannot stride as far as forwards: moving across
    // the cycles' directions (strafing with only forward and backward
    // cycles), the cadence rises so that each foot steps no further
    // sideways per cycle than the legs reach.
    let lateral = local_v.x.abs();
    cap_cadence(&mut ch.cycle_duration, loco.lateral_stride, lateral, floor);
}

/// Shortens `duration` so that a cycle covers no more than `most` at
/// `speed` (a distance per cycle the legs can take), but not below `floor`.
/// Nothing to do when not moving, or when no cycle has weight (`floor`
/// is then not finite).
fn cap_cadence(duration: &mut f32, most: f32, speed: f32, floor: f32) {
    if speed > 1e-6 && floor.is_finite() {
        *duration = duration.min((most / speed).max(floor));
    }
}

/// Step 3: every weighted clip sampled and blended at the clock, into the
/// animated pose and its model space.
fn animated_pose(loco: &Locomotion, ch: &mut Character, surge: bool) {
    blend(
        loco,
        &ch.weights,
        ch.phase,
        ch.idle_time,
        surge,
        &mut ch.scratch,
        &mut ch.animated,
    );
    ch.animated_space
        .compute(&loco.model.skeleton, &ch.animated);
}

/// Plays the clips only: blend weights, clock and the blended pose
/// (steps 1–3), with the model placed at the input and no grounding, no
/// IK and no parking. This is "the raw clips at the same speeds" that
/// `footfall eval --baseline` compares against, and a cheap level of
/// detail for characters too far away to see their feet. Leg phases come
/// from the blended key times; footprints are left as they were.
pub fn animate(loco: &Locomotion, ch: &mut Character, input: &Input) {
    let f = frame(ch, input);
    weights_and_duration(loco, ch, &f);
    ch.phase = cyclic(ch.phase + f.dt / ch.cycle_duration);
    ch.idle_time += f.dt;
    // As authored: the raw clips, without the body's surge.
    animated_pose(loco, ch, false);
    for l in 0..loco.rig.legs.len() {
        let b = leg_blend(loco, &ch.weights, l);
        let stance = loco.motions.leg_stance_time(&ch.weights, l).unwrap_or(0.0);
        let t = cyclic(ch.phase - stance);
        let view = &mut ch.legs[l];
        view.cycle = t;
        view.phase = phase_of(t, &b);
        view.parked = false;
        view.reach_failed = false;
        ch.leg_foot[l] = b.foot;
    }
    ch.pose.locals_mut().copy_from_slice(ch.animated.locals());
    ch.model_space.copy_from(&ch.animated_space);
    ch.root_position = f.position - f.up * loco.rig.ground_height;
    ch.root_orientation = f.orientation;
    ch.started = true;
}

/// Runs one tick for `ch` (see the module docs for the order).
pub fn tick(loco: &Locomotion, ch: &mut Character, input: &Input, ground: &dyn Ground) {
    let f = frame(ch, input);
    let Frame {
        dt,
        position,
        orientation,
        velocity,
        angular,
        up,
        flat_v,
        accel,
    } = f;

    // 1–2. Weights, cycle duration and the clock.
    weights_and_duration(loco, ch, &f);
    // SPEC 4.6: with every leg parked the cycles stop advancing, until
    // one of them needs a step again.
    let halted = ch
        .legs
        .iter()
        .zip(&ch.wants_step)
        .all(|(v, w)| v.parked && !w);
    let restarting = ch.legs.iter().all(|v| v.parked) && ch.wants_step.iter().any(|&w| w);
    if restarting {
        // Restart where the first leg that needs a step is about to lift:
        // every foot stands still, so moving the clock shows nothing, and
        // that leg does not wait most of a cycle while the body walks away.
        let jump = (0..loco.rig.legs.len())
            .filter(|&l| ch.wants_step[l])
            .map(|l| {
                let b = leg_blend(loco, &ch.weights, l);
                let stance = loco.motions.leg_stance_time(&ch.weights, l).unwrap_or(0.0);
                cyclic_forward(cyclic(ch.phase - stance), b.lift)
            })
            .fold(f32::MAX, f32::min);
        if jump < 1.0 {
            ch.phase = cyclic(ch.phase + jump + 1e-4);
        }
    } else if !halted {
        ch.phase = cyclic(ch.phase + dt / ch.cycle_duration);
    }
    ch.idle_time += dt;

    // 3. Animated pose.
    animated_pose(loco, ch, true);
    let sk = &loco.model.skeleton;
    // The clips' ground (the rig's ground height in model space) goes on
    // the terrain: the model's origin sits that much above the root.
    let origin = position - up * loco.rig.ground_height;
    let root = Affine3A::from_rotation_translation(orientation, origin);
    let motion = Motion {
        position,
        orientation,
        velocity,
        angular_speed: angular,
    };
    let gp = GroundingParams::new(loco.params.max_step_height, loco.params.max_slope_deg);

    // 4. Legs: footprints and foot-base targets (world space).
    for l in 0..loco.rig.legs.len() {
        let b = leg_blend(loco, &ch.weights, l);
        let stance = loco.motions.leg_stance_time(&ch.weights, l).unwrap_or(0.0);
        let t = cyclic(ch.phase - stance);
        ch.leg_foot[l] = b.foot;
        let leg = &loco.rig.legs[l];
        // The leg as it will be when a predicted foot lands: its hip
        // carried with the body, its length (off an edge, the footprint
        // goes to the side the leg can reach).
        let hip = ch.animated_space.get(leg.hip as usize).translation;
        let length = chain_length(&ch.animated_space, leg);
        ch.chain_length[l] = length;
        // A footprint is predicted for the leg's stance time, when the
        // body is over it; the foot lands earlier, the body further back.
        let strike_before = (1.0 - b.strike) * ch.cycle_duration;
        let liftoff_after = b.liftoff * ch.cycle_duration;
        let at_landing = |motion: &Motion, dt_ahead: f32| {
            let hip_at = |dt: f32| {
                let p = predict_footprint(motion, Vec3::ZERO, dt.max(0.0));
                p.root + p.orientation * Vec3::from(hip)
            };
            LegReach {
                hip: hip_at(dt_ahead - strike_before),
                liftoff_hip: hip_at(dt_ahead + liftoff_after),
                length,
                ankle: loco.ankle_along_foot[l],
            }
        };
        let view = &mut ch.legs[l];
        let before = view.cycle;
        let predict_how = |dt_ahead: f32, from: Vec3| {
            let p = predict_footprint(&motion, b.stance_offset, dt_ahead);
            let foot = p.orientation * b.foot;
            let reach = at_landing(&motion, dt_ahead);
            ground_footprint(ground, p.position, foot, up, from, Some(&reach), &gp)
        };
        let predict = |dt_ahead: f32, from: Vec3| predict_how(dt_ahead, from).0;
        if !ch.started {
            // Start where the animation has the foot, on the ground.
            let start = root.transform_point3(animated_base(&ch.animated_space, leg, b.foot));
            let foot = orientation * b.foot;
            view.footprint = ground_footprint(ground, start, foot, up, start, None, &gp).0;
            view.next = view.footprint;
            view.previous = view.footprint;
            // Created standing (or nearly): every foot is parked where it
            // stands (SPEC 4.6), so the first step starts with the leg
            // that needs it, not wherever the clock happens to be.
            let standing = flat_v.length() * ch.cycle_duration < loco.params.min_step_distance;
            view.parked = standing;
            if !standing && phase_of(t, &b) == LegPhase::Flight {
                // Starting mid-step: the step goes on to the predicted
                // footprint, from where it must have left for the path to
                // pass through the animated foot now.
                view.next = predict((1.0 - t) * ch.cycle_duration, view.footprint.heel);
                let f = trajectory(loco, &ch.weights, l, t).z;
                if f < 0.9 {
                    let here = view.footprint.heel;
                    let from = (here - view.next.heel * f) / (1.0 - f);
                    view.previous = ground_footprint(ground, from, foot, up, here, None, &gp).0;
                    view.footprint = view.previous;
                }
            }
        } else {
            // When the clock restarts it jumps to the lift of the leg
            // that needs a step; the legs that stay parked pass none of
            // their key times in that jump.
            // Nor does a leg whose cycle has only just begun (its stance
            // time appears with the first weight on a cycle).
            let jumped = (restarting && !ch.wants_step[l]) || !ch.cycling[l];
            let crossed = |x: f32| {
                !jumped && cyclic_forward(before, x) < cyclic_forward(before, t) && before != t
            };
            // Park (SPEC 4.6): at the moment the foot would lift, stay put
            // if the step it would take is too small to be worth it. A
            // parked leg that needs a step again restarts the clock and
            // lifts at its next lift time, so it never jumps mid-step.
            // The decision looks at where the character will be, not
            // only where its velocity points now: starting off, the
            // speed is still growing and a step that looks too short now
            // will be long by the time the foot lands.
            let needs_step = |from: &crate::footstep::Footprint, t_now: f32| {
                let ahead = (1.0 - t_now) * ch.cycle_duration;
                let coming = Motion {
                    velocity: velocity + lean_accel_of(accel, loco) * (0.5 * ahead),
                    ..motion
                };
                let p = predict_footprint(&coming, b.stance_offset, ahead);
                let foot = p.orientation * b.foot;
                let reach = at_landing(&coming, ahead);
                let next =
                    ground_footprint(ground, p.position, foot, up, from.heel, Some(&reach), &gp).0;
                let moved = (next.heel - from.heel).length();
                let turned = next.orientation.angle_between(from.orientation);
                moved >= loco.params.min_step_distance || turned > PARK_MAX_TURN
            };
            if b.cycling && crossed(b.lift) {
                view.parked = !needs_step(&view.footprint, t);
                ch.wants_step[l] = false;
            } else if view.parked {
                ch.wants_step[l] = needs_step(&view.footprint, t);
                // A parked leg that needs a step while the others walk
                // takes it now if its clock is still early enough in the
                // swing, instead of being dragged until its next lift:
                // the step starts from the footprint, over the rest of
                // the swing.
                let swing = matches!(phase_of(t, &b), LegPhase::Lifting | LegPhase::Flight);
                if ch.wants_step[l] && swing && cyclic_forward(t, b.strike) > LATE_STEP_MIN {
                    view.parked = false;
                    ch.wants_step[l] = false;
                    view.previous = view.footprint;
                    ch.step_start[l] = t.max(b.liftoff);
                }
            }
            if !b.cycling {
                view.parked = false;
                ch.wants_step[l] = false;
            }
            // A foot still rolling off its footprint that its leg could not
            // reach last tick (the body has walked on, up a slope or off a
            // crate, further than the clip's push-off stretches) lets go
            // now: its step starts from the footprint over the rest of the
            // swing, instead of the foot being dragged until liftoff.
            if b.cycling
                && !view.parked
                && view.reach_failed
                && may_let_go(t, &b)
                && !ch.released[l]
            {
                ch.released[l] = true;
                view.previous = view.footprint;
                ch.step_start[l] = t;
            }
            if !(may_let_go(t, &b) || phase_of(t, &b) == LegPhase::Flight) || view.parked {
                ch.released[l] = false;
            }
            let took_off = b.cycling && crossed(b.liftoff) && !ch.released[l];
            if took_off {
                view.previous = view.footprint;
                ch.step_start[l] = b.liftoff;
            }
            let phase = leg_phase(view, ch.released[l], t, &b);
            // The blend moves the key times: more weight on a cycle that
            // lifts earlier can carry the liftoff back past the clock,
            // which then never crosses it. Going from the ground into the
            // air is the step's start all the same (else the swing starts
            // from the footprint before, a stride back: a quadruped
            // speeding up dropped its body by half a leg in one tick),
            // over the rest of the swing.
            if b.cycling
                && !took_off
                && !ch.released[l]
                && phase == LegPhase::Flight
                && view.phase != LegPhase::Flight
            {
                view.previous = view.footprint;
                ch.step_start[l] = t;
            }
            if matches!(phase, LegPhase::Lifting | LegPhase::Flight) {
                let ahead = (1.0 - t) * ch.cycle_duration;
                let (wanted, how) = predict_how(ahead, view.footprint.heel);
                // In the air, a prediction that only found ground by
                // falling back towards the foot (the predicted spot is a
                // wall or a hole this tick) does not replace a target the
                // foot is already heading for: grounding can flip between
                // two ticks, and the foot would jump with it.
                if phase == LegPhase::Lifting || how != Grounding::FellBack {
                    view.next = wanted;
                }
            }
            if b.cycling && crossed(b.strike) && !view.parked {
                view.footprint = view.next;
            }
        }
        let phase = leg_phase(view, ch.released[l], t, &b);
        ch.cycling[l] = b.cycling;
        ch.may_let_go[l] = may_let_go(t, &b);
        view.cycle = t;
        view.phase = phase;
        // A step begun late (un-parked mid-swing, or let go early) runs
        // the whole step shape over what is left of the swing.
        let start = if ch.released[l] {
            ch.step_start[l].min(b.strike)
        } else {
            ch.step_start[l].clamp(b.liftoff, b.strike)
        };
        view.progress = match phase {
            LegPhase::Flight => ((t - start) / (b.strike - start).max(1e-4)).clamp(0.0, 1.0),
            _ => 0.0,
        };
        let foot = orientation * b.foot;
        // The foot turned to the ground, once per tick: the flight's
        // clearance probes it, the IK below turns the ankle goal by it
        // and the leg solve tilts the foot by it.
        let turn = foot_turn(loco, view, foot, up);
        ch.foot_turn[l] = turn;
        // In flight, an end of the animated foot under the clip's own
        // floor is turned out of it about the ankle (the smallest change
        // that does), within what the tilt to the ground leaves of the max
        // foot rotation; what is still under is raised (the clearance).
        // The turn fades in after liftoff and out before the strike, so
        // the foot does not flip as it leaves or meets the ground.
        // Rolling off (lift → liftoff) too: clips roll the foot about a
        // point behind the toe tip and push the tip through the floor
        // (RobotExpressive's by up to 0.08 leg), and raising the foot out
        // bends a nearly straight knee by tens of degrees. Turned, the
        // foot is set on its footprint by its turned base (below), so the
        // end that touches stays where it touches: the turn rolls the foot
        // about it instead of sliding it. Faded over the second half of
        // the roll to the share kept through liftoff (held whole to
        // liftoff, the pinned toe pulls the ankle back out of the leg's
        // reach as the body walks on), from which the swing's grows; a
        // foot with no roll starts its swing unturned.
        let rolls = b.liftoff - b.lift > 1e-4;
        let fade = match phase {
            LegPhase::Flight => {
                let s = view.progress;
                let kept = if rolls { ROLL_PITCH_KEPT } else { 0.0 };
                let grow = kept + (1.0 - kept) * smoothstep(0.0, PITCH_FADE, s);
                grow * (1.0 - smoothstep(1.0 - PITCH_FADE, 1.0, s))
            }
            LegPhase::Lifting if rolls => {
                let u = ((t - b.lift) / (b.liftoff - b.lift)).clamp(0.0, 1.0);
                1.0 - (1.0 - ROLL_PITCH_KEPT) * smoothstep(1.0 - ROLL_PITCH_FADE, 1.0, u)
            }
            _ => 0.0,
        };
        let pitch = if fade <= 0.0 {
            Quat::IDENTITY
        } else {
            let ms = &ch.animated_space;
            let ankle = ms.get(leg.ankle as usize).transform_point3(Vec3::ZERO);
            let heel = ms.get(leg.ankle as usize).transform_point3(leg.heel_offset);
            let toe = ms
                .get(leg.toe as usize)
                .transform_point3(leg.toe_tip_offset);
            let tilt = (turn * up).angle_between(up);
            let room = loco.params.max_foot_rotation_deg.to_radians() - tilt;
            Quat::IDENTITY.slerp(
                pitch_out_of_floor(ankle, heel, toe, loco.rig.ground_height, room),
                fade,
            )
        };
        ch.foot_pitch[l] = pitch;
        view.base_target = match phase {
            LegPhase::Flight => {
                let s = view.progress;
                let t_shape = b.liftoff + s * (b.strike - b.liftoff);
                let ends = FlightEnds {
                    from: view.previous.heel,
                    from_normal: view.previous.normal,
                    to: view.next.heel,
                    to_normal: view.next.normal,
                };
                let along = view.next.heel - view.previous.heel;
                let flat = |v: Vec3| v - up * v.dot(up);
                let mut shape = trajectory(loco, &ch.weights, l, t_shape);
                shape.z = bounded_reach(
                    ground,
                    &ends,
                    flat(foot),
                    up,
                    shape.z,
                    gp.edge_tolerance * b.foot.length().max(1e-3),
                    gp.max_step_height,
                );
                let on_path = flight_point(&ends, up, shape, s);
                // Down a long descent the line between the footprints runs
                // above the body: the foot follows its animation down
                // instead of rising to the hips (`step_path::descent`).
                let animated =
                    root.transform_point3(animated_base(&ch.animated_space, leg, b.foot))
                        - up * ch.lowering;
                let on_path = on_path
                    - up * descent_drop(
                        ground,
                        &ends,
                        on_path,
                        animated,
                        up,
                        gp.max_step_height.max(1e-4),
                        s,
                    );
                // Raise it where the ground under and ahead of the foot
                // is higher than the path (SPEC 4.3's "better").
                let ahead = flat(along).normalize_or(flat(foot).normalize_or_zero());
                // The foot as it will be turned (tilted from the ground it
                // left to the ground it goes to): on a slope a level foot
                // would have its toe in the hill, and the foot would be
                // thrown up by that much as it lifts.
                // Probed where the foot is: from its heel to its toe as
                // animated and turned out of the floor (a paw curled under
                // its wrist, or uncurled by the turn, is not where the
                // stance foot vector from its base would put it).
                let (probe_base, turned, hang) =
                    flight_extent(&ch.animated_space, leg, b.foot, pitch);
                let probe = FootInFlight {
                    base: on_path + turn * (orientation * probe_base),
                    foot: turn * (orientation * turned),
                    ahead,
                    hang,
                    min_reach_ahead: 0.25 * loco.leg_length,
                    look_ahead: 1.0 - smoothstep(0.5, 0.9, s),
                };
                // The margin fades out at both ends, where the animator's
                // foot meets the ground.
                let margin = FLIGHT_MARGIN * loco.leg_length * (std::f32::consts::PI * s).sin();
                on_path + up * clearance(ground, &probe, up, margin, gp.max_step_height)
            }
            // Coming down (strike → land), the foot base goes on along the
            // step shape from where the swing left it and reaches its
            // footprint as the foot is fully down. The shape ends at the
            // footprint only when the clip's foot stands still once down:
            // the fox's Run touches a front paw down a third of a leg short
            // of where it stands and slides it on, and pinning the base to
            // the footprint at the strike made the foot jump there out of
            // the leg's reach (the body dropped a third of a leg). Raised
            // like a swinging foot where the ground needs it, with no
            // margin (it is touching down).
            LegPhase::Landing if b.land - b.strike > 1e-4 => {
                let u = ((t - b.strike) / (b.land - b.strike)).clamp(0.0, 1.0);
                let ends = FlightEnds {
                    from: view.previous.heel,
                    from_normal: view.previous.normal,
                    to: view.footprint.heel,
                    to_normal: view.footprint.normal,
                };
                let mut shape = trajectory(loco, &ch.weights, l, t);
                shape.y = shape.y.max(0.0);
                let on_path = flight_point(&ends, up, shape, 1.0)
                    .lerp(view.footprint.heel, smoothstep(0.0, 1.0, u));
                let flat = |v: Vec3| v - up * v.dot(up);
                let (probe_base, turned, hang) =
                    flight_extent(&ch.animated_space, leg, b.foot, Quat::IDENTITY);
                let probe = FootInFlight {
                    base: on_path + turn * (orientation * probe_base),
                    foot: turn * (orientation * turned),
                    ahead: flat(view.footprint.heel - view.previous.heel)
                        .normalize_or(flat(foot).normalize_or_zero()),
                    hang,
                    min_reach_ahead: 0.0,
                    look_ahead: 0.0,
                };
                on_path + up * clearance(ground, &probe, up, 0.0, gp.max_step_height)
            }
            _ => view.footprint.heel,
        };
    }

    // 5. Body: hug the ground under the feet, lean into acceleration and
    // climbs (SPEC 4.7).
    for (f, v) in ch.feet.iter_mut().zip(&ch.legs) {
        *f = v.footprint.heel;
    }
    let normal = ground_normal(&ch.feet, up);
    let p = &loco.params;
    let (hug_x, hug_z) = (p.ground_hug_x.unwrap_or(0.0), p.ground_hug_z.unwrap_or(0.0));
    let hug = hug_rotation(orientation, normal, hug_x, hug_z);
    let climb = climb_slope(&ch.feet, up, flat_v, CLIMB_SPREAD * loco.leg_length);
    // The cadence and the lean follow the climb smoothly: on stairs the
    // fit through the footprints jumps with every step, and a lean that
    // followed it at once would swing the body about its hips by several
    // degrees in one tick (the lean's own sensitivity smooths on top).
    let k = if dt > 0.0 {
        1.0 - (-dt / CLIMB_SMOOTHING).exp()
    } else {
        0.0
    };
    ch.climb += (climb - ch.climb) * k;
    // A game may change velocity in one tick; lean no further than the
    // largest acceleration the cycles are built to follow.
    let lean_accel = lean_accel_of(accel, loco);
    ch.lean.update(
        lean_accel,
        ch.climb,
        p.accelerate_tilt_sensitivity,
        p.climb_tilt_sensitivity,
        dt,
    );
    let lean = lean_rotation(
        orientation,
        &ch.lean,
        p.accelerate_tilt,
        p.climb_tilt,
        hug_x,
        hug_z,
    );
    let hugged = (hug * orientation).normalize();
    let body = (lean * hugged).normalize();
    // Hugging turns the body about the ground under it; leaning tilts it
    // about the hips (a walker leans into a climb from the pelvis, it does
    // not swing its hips forward over the ground point).
    let pelvis = Vec3::Y * loco.hip_height;
    let origin = origin + hugged * pelvis - body * pelvis;
    let root = Affine3A::from_rotation_translation(body, origin);

    // 6–7. Targets for the ankles, hip lowering, IK.
    let mut lowering = 0.0f32;
    let mut reach = [Reach {
        hip: Vec3::ZERO,
        target: Vec3::ZERO,
        length: 0.0,
    }; 1];
    for (l, leg) in loco.rig.legs.iter().enumerate() {
        let ms = &ch.animated_space;
        let ankle = ms.get(leg.ankle as usize).transform_point3(Vec3::ZERO);
        let hip = root.transform_point3(ms.get(leg.hip as usize).transform_point3(Vec3::ZERO));
        // Where the ankle must go (world): the foot base on its target,
        // the foot turned to the ground about it.
        let turn = ch.foot_turn[l];
        // A rolling foot goes on its footprint as turned out of the floor
        // (the end it rolls on stays put); a swinging one's path is the
        // clip's base, and its turn is in the clearance.
        let pitch = ch.foot_pitch[l];
        let base = if ch.legs[l].phase == LegPhase::Lifting {
            pitched_base(ms, leg, ch.leg_foot[l], ankle, pitch)
        } else {
            animated_base(ms, leg, ch.leg_foot[l])
        };
        let goal = ch.legs[l].base_target + turn * (orientation * (ankle - base));
        // Last guard: neither end of the foot below the ground. Clips often
        // roll the foot about a point behind the toe tip, pushing the tip
        // through the floor as the heel rises; the foot is raised instead
        // (by no more than a tenth of a leg: a toe touching a riser is not
        // lifted onto the step).
        let heel_a = ms.get(leg.ankle as usize).transform_point3(leg.heel_offset);
        let toe_a = ms
            .get(leg.toe as usize)
            .transform_point3(leg.toe_tip_offset);
        let ends = [heel_a, toe_a].map(|end| goal + turn * (orientation * (pitch * (end - ankle))));
        let sink = depth_below_ground(ground, ends, up, gp.max_step_height.max(1e-4));
        let goal = goal + up * sink.clamp(0.0, GUARD_MAX * loco.leg_length);
        ch.ankle_goal[l] = goal;
        let length = ch.chain_length[l];
        // A separate foot effector rides at its animated offset from the
        // chain's tip (see `solve_leg`): the chain must reach the tip.
        let tip_goal = if leg.separate_foot() {
            let tip = ms
                .get(leg.chain[leg.chain.len() - 1] as usize)
                .transform_point3(Vec3::ZERO);
            goal + root.transform_vector3(tip - ankle)
        } else {
            goal
        };
        reach[0] = Reach {
            hip,
            target: tip_goal,
            length: length * MAX_EXTENSION,
        };
        // Any leg that cannot reach pulls the body down (SPEC 4.5).
        let cap = loco.params.max_ik_adjustment;
        lowering = lowering.max(hip_lowering(&reach, up, cap));
    }
    // The whole body goes down at once when a leg needs it, and comes
    // back up smoothly (never a pop upwards when a foot lets go).
    let relax = if dt > 0.0 {
        (-dt / LOWERING_RELAX).exp()
    } else {
        1.0
    };
    let lowering = lowering.max(ch.lowering * relax);
    ch.lowering = lowering;
    // The whole body goes down; the feet stay on their world targets.
    ch.root_position = origin - up * lowering;
    ch.root_orientation = body;
    let root = Affine3A::from_rotation_translation(body, ch.root_position);
    let to_char = root.inverse();
    ch.pose.locals_mut().copy_from_slice(ch.animated.locals());
    for (l, leg) in loco.rig.legs.iter().enumerate() {
        let at = Placement {
            to_char,
            up,
            orientation,
            body,
            ground,
            probe: gp.max_step_height.max(1e-4),
            knee_move: KNEE_SWING_SPEED * loco.leg_length * dt,
        };
        solve_leg(loco, ch, l, leg, &at);
    }
    ch.model_space.compute(sk, &ch.pose);
    ch.started = true;
}

/// A leg's length along its chain, hip to ankle (character space).
fn chain_length(ms: &crate::ModelSpace, leg: &crate::Leg) -> f32 {
    leg.chain
        .windows(2)
        .map(|w| {
            ms.get(w[0] as usize)
                .translation
                .distance(ms.get(w[1] as usize).translation)
        })
        .sum()
}

/// The acceleration the cycles can follow: a game may change velocity in
/// one tick, but no step is planned or leaned for beyond this.
fn lean_accel_of(accel: Vec3, loco: &Locomotion) -> Vec3 {
    accel.clamp_length_max(loco.params.max_step_acceleration)
}

/// The ground's rise per unit of travel along the direction of motion,
/// fitted through the footprints (least squares of height against
/// distance along travel); 0 when standing or when the feet do not spread
/// along the travel direction.
fn climb_slope(feet: &[Vec3], up: Vec3, velocity: Vec3, min_spread: f32) -> f32 {
    let dir = velocity.normalize_or_zero();
    if dir == Vec3::ZERO || feet.len() < 2 {
        return 0.0;
    }
    let n = feet.len() as f32;
    let (mx, my) = feet.iter().fold((0.0, 0.0), |(x, y), f| {
        (x + f.dot(dir) / n, y + f.dot(up) / n)
    });
    let (mut sxy, mut sxx) = (0.0f32, 0.0f32);
    for f in feet {
        let (x, y) = (f.dot(dir) - mx, f.dot(up) - my);
        sxy += x * y;
        sxx += x * x;
    }
    // Feet side by side say nothing about the slope along the travel:
    // trust the fit only as far as the feet spread along it (a fit over
    // two nearly level footprints a hair apart would be any slope at all).
    let spread = (sxx / n).sqrt();
    if spread < 1e-6 {
        return 0.0;
    }
    let trust = (spread / min_spread.max(1e-6)).min(1.0);
    (sxy / sxx).clamp(-10.0, 10.0) * trust
}

/// The animated foot base (SPEC 2.6) in character space: the heel while
/// the heel is down, the toe shifted back by the stance foot vector while
/// the toe is, so it stays put through the roll as the analysis found.
/// `foot` is the blended heel → toe vector at stance (character space).
fn animated_base(ms: &crate::ModelSpace, leg: &crate::Leg, foot: Vec3) -> Vec3 {
    base_of(ms, leg, foot, |p| p)
}

/// [`animated_base`] of the foot turned by `pitch` about its `ankle`
/// (the balance stays the clip's).
fn pitched_base(
    ms: &crate::ModelSpace,
    leg: &crate::Leg,
    foot: Vec3,
    ankle: Vec3,
    pitch: Quat,
) -> Vec3 {
    base_of(ms, leg, foot, |p| ankle + pitch * (p - ankle))
}

/// The base of the animated foot with its ends moved by `turn`, weighed
/// by the balance of the ends as animated.
fn base_of(
    ms: &crate::ModelSpace,
    leg: &crate::Leg,
    foot: Vec3,
    turn: impl Fn(Vec3) -> Vec3,
) -> Vec3 {
    let heel = ms.get(leg.ankle as usize).transform_point3(leg.heel_offset);
    let toe = ms
        .get(leg.toe as usize)
        .transform_point3(leg.toe_tip_offset);
    let k = crate::analysis::AnalysisOptions::default().balance_sharpness;
    let b = crate::analysis::footbase::balance(heel, toe, leg.foot_length, k);
    crate::analysis::footbase::base(turn(heel), turn(toe), foot, b)
}

/// The foot turned to the ground (world space): tilted from up to the
/// ground normal (capped), and turned about it to the footprint's
/// heading, so a planted foot does not swivel while the body turns. In
/// flight both blend from the footprint left to the one ahead. The
/// animated foot is flat in the frame the game gave (`orientation`), not
/// in the leaned body, so the turn applies in that frame: `heading` is
/// the stance foot vector turned by it.
fn foot_turn(loco: &Locomotion, view: &LegView, heading: Vec3, up_world: Vec3) -> Quat {
    let max_tilt = loco.params.max_foot_rotation_deg.to_radians();
    // The footprint's frame: forward along its heel → toe line (so both
    // ends sit on their hits even where the ground curves between them),
    // up along its normal made perpendicular to that.
    let frame = |forward: Vec3, up: Vec3| -> Option<glam::Mat3> {
        let z = forward.try_normalize()?;
        let y = (up - z * up.dot(z)).try_normalize()?;
        Some(glam::Mat3::from_cols(y.cross(z), y, z))
    };
    let turn_to = |fp: &crate::footstep::Footprint| {
        let flat = |v: Vec3| v - up_world * v.dot(up_world);
        let (Some(from), Some(to)) = (
            frame(flat(heading), up_world),
            frame(fp.toe - fp.heel, fp.normal.normalize_or(up_world)),
        ) else {
            return Quat::IDENTITY;
        };
        let turn = Quat::from_mat3(&(to * from.transpose())).normalize();
        // Capped (SPEC 4.4): no more tilt than the max foot rotation; the
        // heading is always followed.
        let tilt = (turn * up_world).angle_between(up_world);
        if tilt <= max_tilt {
            return turn;
        }
        let yaw = frame(flat(fp.toe - fp.heel), up_world).map_or(Quat::IDENTITY, |y| {
            Quat::from_mat3(&(y * from.transpose())).normalize()
        });
        yaw.slerp(turn, max_tilt / tilt).normalize()
    };
    match view.phase {
        LegPhase::Flight => turn_to(&view.previous)
            .slerp(turn_to(&view.next), view.progress)
            .normalize(),
        _ => turn_to(&view.footprint),
    }
}

fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The animated foot in flight as the clearance probes it (character
/// space, relative to its foot base): the offset of its heel from the
/// base and its heel → toe vector, both along the ground, and how far its
/// lowest end hangs below the base (negative when both ends are above
/// it), all with the foot turned by `pitch` about the ankle.
fn flight_extent(
    ms: &crate::ModelSpace,
    leg: &crate::Leg,
    foot: Vec3,
    pitch: Quat,
) -> (Vec3, Vec3, f32) {
    let base = animated_base(ms, leg, foot);
    let ankle = ms.get(leg.ankle as usize).transform_point3(Vec3::ZERO);
    let turned = |p: Vec3| ankle + pitch * (p - ankle);
    let heel = turned(ms.get(leg.ankle as usize).transform_point3(leg.heel_offset));
    let toe = turned(
        ms.get(leg.toe as usize)
            .transform_point3(leg.toe_tip_offset),
    );
    let level = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    (
        level(heel - base),
        level(toe - heel),
        base.y - heel.y.min(toe.y),
    )
}

/// Where the character stands this tick, for the leg solves.
#[derive(Clone, Copy)]
struct Placement<'g> {
    /// World → character space (after hip lowering).
    to_char: Affine3A,
    up: Vec3,
    /// The orientation the game gave, and the body's (hugged, leaned).
    orientation: Quat,
    body: Quat,
    /// The ground, and how far above a foot end to probe it from.
    ground: &'g dyn Ground,
    probe: f32,
    /// How far a knee may move this tick turning round to the side the
    /// clip bends it.
    knee_move: f32,
}

fn solve_leg(loco: &Locomotion, ch: &mut Character, l: usize, leg: &crate::Leg, at: &Placement) {
    let Placement {
        to_char,
        up: up_world,
        orientation,
        body,
        ground: terrain,
        probe,
        knee_move,
    } = *at;
    let sk = &loco.model.skeleton;
    let ms = &ch.animated_space;
    let mut view = ch.legs[l];
    let ankle_m = ms.get(leg.ankle as usize);
    let ankle = ankle_m.transform_point3(Vec3::ZERO);
    let tilt = (body.inverse() * ch.foot_turn[l] * orientation * ch.foot_pitch[l]).normalize();
    let wanted = to_char.transform_point3(ch.ankle_goal[l]);
    // The cap (SPEC 4.5) limits what the IK adds to the animation, not
    // the terrain under it: measure from the animated ankle carried to
    // the level of the ground the foot is on (or between, in flight), so
    // a foot may follow a flight of stairs but not be wrenched sideways.
    let ground = match view.phase {
        LegPhase::Flight => view.previous.heel.lerp(view.next.heel, view.progress),
        _ => view.footprint.heel,
    };
    let up_c = to_char.transform_vector3(up_world).normalize_or(Vec3::Y);
    let level = to_char.transform_point3(ground).dot(up_c);
    // (Where the body already leans or hugs the ground, the animated
    // ankle itself may be the nearer reference: take the nearer.)
    let carried = ankle + up_c * level;
    let reference = if wanted.distance(ankle) <= wanted.distance(carried) {
        ankle
    } else {
        carried
    };
    // A foot in the air is not capped: it has no ground to be wrenched
    // towards, only the step path, and a capped swing would jump to its
    // footprint at touch-down (out-of-reach swings tuck in below).
    let target = if view.phase == LegPhase::Flight {
        wanted
    } else {
        cap_displacement(reference, wanted, loco.params.max_ik_adjustment)
    };
    // Held back by the displacement cap: the foot is not where the ground
    // wants it.
    let capped = (target - wanted).length() > 1e-4 * (1.0 + wanted.length());
    // A foot rolling off its footprint, or planted behind the body, that
    // the cap would hold back (the body has gone on further than the
    // clip's push-off stretches) lets go now, before it is dragged: its
    // swing starts from the footprint (where the foot is this tick), over
    // the rest of the swing. (One the leg cannot reach for other reasons
    // lets go on the next tick, in `tick`.)
    let (target, capped) = if capped
        && ch.may_let_go[l]
        && view.phase != LegPhase::Flight
        && ch.cycling[l]
        && !view.parked
        && !ch.released[l]
    {
        ch.released[l] = true;
        ch.step_start[l] = view.cycle;
        view.previous = view.footprint;
        view.phase = LegPhase::Flight;
        view.progress = 0.0;
        ch.legs[l] = view;
        (wanted, false)
    } else {
        (target, capped)
    };
    // Pulled back towards the animation, the foot may be pulled into the
    // ground (the animated ankle carried to the footprint's level is below
    // a foot that rolls up onto its toe): keep both ends out of it, as the
    // goal was kept (the guard in `tick`).
    let target = if capped {
        let from_char = to_char.inverse();
        let heel = ankle_m.transform_point3(leg.heel_offset);
        let toe = ms
            .get(leg.toe as usize)
            .transform_point3(leg.toe_tip_offset);
        let ends = [heel, toe].map(|end| from_char.transform_point3(target + tilt * (end - ankle)));
        let sink = depth_below_ground(terrain, ends, up_world, probe);
        target + up_c * sink.clamp(0.0, GUARD_MAX * loco.leg_length)
    } else {
        target
    };

    // Chain IK: deltas D_i (pre-multiplied onto each chain joint's global
    // rotation, totals including the parents' turns).
    let m = leg.chain.len();
    for (i, &j) in leg.chain.iter().enumerate() {
        ch.chain_pos[i] = ms.get(j as usize).transform_point3(Vec3::ZERO);
        ch.chain_ori[i] = crate::math::rotation_of(ms.get(j as usize));
    }
    let tip_target = if leg.separate_foot() {
        // The chain's tip carries the foot as animated: keep its offset.
        let tip = ch.chain_pos[m - 1];
        target + (tip - ankle)
    } else {
        target
    };
    // A foot in the air has no ground to reach: where the straight path
    // between two footprints leaves the leg's reach (a tight turn, a long
    // step), the swing tucks in towards the hip instead of reaching for
    // it.
    let (tip_target, target) = if view.phase == LegPhase::Flight {
        let hip = ch.chain_pos[0];
        let reach: f32 = ch.chain_pos[..m]
            .windows(2)
            .map(|w| w[0].distance(w[1]))
            .sum::<f32>()
            * MAX_EXTENSION
            * 0.995;
        let tucked = hip + (tip_target - hip).clamp_length_max(reach);
        (tucked, target + (tucked - tip_target))
    } else {
        (tip_target, target)
    };
    let clamped = if m == 3 {
        let s = solve_two_bone_sided(
            &TwoBone {
                hip: ch.chain_pos[0],
                knee: ch.chain_pos[1],
                ankle: ch.chain_pos[2],
            },
            tip_target,
            ch.chain_pos[1] + loco.knee_directions[l] * loco.leg_length,
            &mut ch.knee_side[l],
            knee_move,
        );
        ch.chain_rot[0] = s.hip;
        ch.chain_rot[1] = s.knee * s.hip;
        s.clamped
    } else {
        solve_chain(&ch.chain_pos[..m], tip_target, &mut ch.chain_rot[..m - 1]).clamped
    };
    // Write local rotations: local' = parent'⁻¹ · D · global, where a
    // joint's new global is its old one carried by the turn of the chain
    // segment it hangs from. (The parent of a chain joint need not be the
    // previous chain joint: rigs have twist and helper joints between.)
    ch.chain_new[0] = ch.chain_pos[0];
    for i in 1..m {
        let d = ch.chain_rot[(i - 1).min(m - 2)];
        ch.chain_new[i] = ch.chain_new[i - 1] + d * (ch.chain_pos[i] - ch.chain_pos[i - 1]);
    }
    // Capped, or out of reach: the solved tip misses its target by more
    // than a hair (a leg the clip itself holds straight is solved to just
    // short of straight, which is not a miss).
    let miss = ch.chain_new[m - 1].distance(tip_target);
    ch.legs[l].reach_failed = capped || (clamped && miss > REACH_TOLERANCE * loco.leg_length);
    // A joint's new global rotation: its animated one turned by the
    // chain segment that carries it. (The turn is about a point, which
    // moves translations, not rotations, so the rotations need no
    // matrices: the chain joints' animated rotations are taken from their
    // matrices once, in `chain_ori`, and reused as the next joint's
    // parent.)
    let turned = |ch: &Character, j: u16| -> Quat {
        let (k, old) = match leg.chain.iter().position(|&c| c == j) {
            Some(i) => (Some(i), ch.chain_ori[i]),
            None => (
                carrier(sk, &leg.chain, j),
                crate::math::rotation_of(ms.get(j as usize)),
            ),
        };
        match k {
            Some(k) => (ch.chain_rot[k.min(m - 2)] * old).normalize(),
            None => old,
        }
    };
    let parent_turned =
        |ch: &Character, j: u16| sk.parent(j).map_or(Quat::IDENTITY, |p| turned(ch, p));
    for (i, &j) in leg.chain.iter().enumerate().take(m - 1) {
        let new = (ch.chain_rot[i] * ch.chain_ori[i]).normalize();
        let parent = parent_turned(ch, j);
        ch.pose[j as usize].rotation = (parent.inverse() * new).normalize();
    }
    // The foot: its animated orientation turned by the tilt.
    let foot_new = (tilt * crate::math::rotation_of(ankle_m)).normalize();
    let parent = parent_turned(ch, leg.ankle);
    ch.pose[leg.ankle as usize].rotation = (parent.inverse() * foot_new).normalize();
    if leg.separate_foot() {
        // Its position too, through the full matrix of its parent carried
        // by the chain.
        let p = sk.parent(leg.ankle).map_or(Affine3A::IDENTITY, |p| {
            let old = *ms.get(p as usize);
            match carrier(sk, &leg.chain, p) {
                Some(k) => {
                    let d = ch.chain_rot[k.min(m - 2)];
                    Affine3A::from_translation(ch.chain_new[k])
                        * Affine3A::from_quat(d)
                        * Affine3A::from_translation(-ch.chain_pos[k])
                        * old
                }
                None => old,
            }
        });
        ch.pose[leg.ankle as usize].translation = p.inverse().transform_point3(target);
    }
}

/// The index in `chain` of the deepest chain joint among `j` and its
/// ancestors: the segment whose IK turn carries `j` along.
fn carrier(sk: &crate::Skeleton, chain: &[u16], j: u16) -> Option<usize> {
    let mut at = Some(j);
    while let Some(x) = at {
        if let Some(i) = chain.iter().position(|&c| c == x) {
            return Some(i);
        }
        at = sk.parent(x);
    }
    None
}

/// The step path leg `leg` is on this tick, for drawing: `out.len()`
/// points from the footprint it left to the one it is heading for, with
/// the animator's step shape and the obstacle arc (SPEC 4.3; the terrain
/// probes that can raise the foot further, or hold a paw's reach past its
/// footprint short of a riser, are applied per tick and not shown here). Returns false, writing nothing, when the leg is not in
/// flight or `leg` is out of range.
pub fn flight_path(loco: &Locomotion, ch: &Character, leg: usize, out: &mut [Vec3]) -> bool {
    let Some(view) = ch.legs.get(leg) else {
        return false;
    };
    if view.phase != LegPhase::Flight || out.is_empty() {
        return false;
    }
    let b = leg_blend(loco, &ch.weights, leg);
    let up = ch.root_orientation * Vec3::Y;
    let ends = FlightEnds {
        from: view.previous.heel,
        from_normal: view.previous.normal,
        to: view.next.heel,
        to_normal: view.next.normal,
    };
    let n = out.len();
    for (k, p) in out.iter_mut().enumerate() {
        let s = if n == 1 {
            1.0
        } else {
            k as f32 / (n - 1) as f32
        };
        let t_shape = b.liftoff + s * (b.strike - b.liftoff);
        *p = flight_point(&ends, up, trajectory(loco, &ch.weights, leg, t_shape), s);
    }
    true
}
