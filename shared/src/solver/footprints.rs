//! Step 4a (SPEC 4.1, 4.2, 4.6): one leg's cycle time and phase; its next
//! footprint predicted and grounded while the foot is up, the planted one
//! kept; parking and un-parking; a rolling foot its leg could not reach
//! let go early.

use super::{
    foot_base::animated_base,
    frame::Frame,
    gait::{leg_blend, leg_phase, may_let_go, phase_of, trajectory, LegBlend},
    locomotion::Locomotion,
    posture::lean_accel_of,
    reach::chain_length,
    state::{Character, LegPhase},
    tick::TickContext,
};
use crate::{
    footstep::{ground_footprint, predict_footprint, Grounding, LegReach, Motion},
    math::{cyclic, cyclic_forward},
};
use glam::Vec3;

/// A parked leg steps anyway when its footprint would turn more than this
/// (radians): turning on the spot needs steps even when they are short.
const PARK_MAX_TURN: f32 = 0.26;
/// A parked leg may start a late step only with at least this much of its
/// cycle left before strike.
const LATE_STEP_MIN: f32 = 0.15;

/// Step 4a for leg `l`: updates its footprints, parking and phase, and
/// returns its cycle time and blended key times.
pub(super) fn footprints(
    loco: &Locomotion,
    ch: &mut Character,
    l: usize,
    cx: &TickContext,
) -> (f32, LegBlend) {
    let Frame {
        orientation,
        velocity,
        up,
        flat_v,
        accel,
        ..
    } = cx.frame;
    let TickContext {
        ground,
        root,
        motion,
        gp,
        restarting,
        ..
    } = *cx;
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
        let start = root.transform_point3(animated_base(&ch.foot_ends[l], leg, b.foot));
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
        if b.cycling && !view.parked && view.reach_failed && may_let_go(t, &b) && !ch.released[l] {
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
        // Likewise at the other end: less weight on a cycle that strikes
        // late can carry the strike back past the clock. Coming down out
        // of the air is the step's end all the same (else the foot lands
        // on the footprint it left, a stride back: the Fox sweeping from
        // its Walk to its Run landed a hind paw 4.5 leg lengths behind
        // its hip and the body dropped half a leg).
        let came_down = !jumped
            && view.phase == LegPhase::Flight
            && matches!(phase, LegPhase::Landing | LegPhase::Planted);
        if b.cycling && (crossed(b.strike) || came_down) && !view.parked {
            view.footprint = view.next;
        }
    }
    let phase = leg_phase(view, ch.released[l], t, &b);
    ch.cycling[l] = b.cycling;
    ch.may_let_go[l] = may_let_go(t, &b);
    view.cycle = t;
    view.phase = phase;
    (t, b)
}
