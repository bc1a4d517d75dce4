//! Steps 1–2 (SPEC 3.1–3.3, 4.6): blend weights from the velocity, the
//! cycle duration (with the climb and sideways caps), and the shared
//! clock, which stops while every leg is parked.

use super::{frame::Frame, gait::leg_blend, locomotion::Locomotion, state::Character};
use crate::{
    blend::Motion as BlendMotionInput,
    math::{cyclic, cyclic_forward},
};
use glam::Vec3;

/// Most height (leg lengths) a cycle may climb or descend on a slope.
const MAX_RISE: f32 = 0.45;
/// Fastest cadence the sideways rule may ask for, as a fraction of the
/// native cycle duration.
const MIN_CYCLE_FRACTION: f32 = 0.4;

/// Steps 1–2: blend weights from the velocity, then the cycle duration.
pub(super) fn weights_and_duration(loco: &Locomotion, ch: &mut Character, f: &Frame) {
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

/// Advances the shared clock by `dt`, or not at all while every leg is
/// parked; restarts it at the lift of the first parked leg that needs a
/// step. Returns whether it restarted this tick.
pub(super) fn advance_clock(loco: &Locomotion, ch: &mut Character, dt: f32) -> bool {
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
    restarting
}
