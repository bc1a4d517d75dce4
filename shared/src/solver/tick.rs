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

use super::{
    blend_pose::blend,
    cadence::{advance_clock, weights_and_duration},
    foot_base::FootEnds,
    foot_target::foot_target,
    footprints::footprints,
    frame::{frame, Frame},
    gait::{leg_blend, phase_of},
    leg_ik::{solve_leg, Placement, KNEE_SWING_SPEED},
    locomotion::Locomotion,
    posture::posture,
    reach::lower_hips,
    state::*,
};
use crate::{
    footstep::{GroundingParams, Motion},
    math::cyclic,
    terrain::Ground,
};
use glam::{Affine3A, Vec3};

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

/// What every stage of one tick reads: the input made safe, the animated
/// pose's placement at the input, and how footprints are grounded.
#[derive(Clone, Copy)]
pub(super) struct TickContext<'g> {
    pub(super) frame: Frame,
    pub(super) ground: &'g dyn Ground,
    /// Where the model's origin goes: the clips' ground (the rig's ground
    /// height in model space) on the terrain.
    pub(super) origin: Vec3,
    /// Model space → world for the animated pose at `origin`, before the
    /// body hugs the ground or leans.
    pub(super) root: Affine3A,
    pub(super) motion: Motion,
    pub(super) gp: GroundingParams,
    /// The clock restarted this tick (see [`advance_clock`]).
    pub(super) restarting: bool,
}

/// Runs one tick for `ch` (see the module docs for the order).
pub fn tick(loco: &Locomotion, ch: &mut Character, input: &Input, ground: &dyn Ground) {
    let f = frame(ch, input);

    // 1–2. Weights, cycle duration and the clock.
    weights_and_duration(loco, ch, &f);
    let restarting = advance_clock(loco, ch, f.dt);

    // 3. Animated pose.
    animated_pose(loco, ch, true);
    for (e, leg) in ch.foot_ends.iter_mut().zip(&loco.rig.legs) {
        *e = FootEnds::of(&ch.animated_space, leg);
    }
    let origin = f.position - f.up * loco.rig.ground_height;
    let cx = TickContext {
        frame: f,
        ground,
        origin,
        root: Affine3A::from_rotation_translation(f.orientation, origin),
        motion: Motion {
            position: f.position,
            orientation: f.orientation,
            velocity: f.velocity,
            angular_speed: f.angular,
        },
        gp: GroundingParams::new(loco.params.max_step_height, loco.params.max_slope_deg),
        restarting,
    };

    // 4. Legs: footprints and foot-base targets (world space).
    for l in 0..loco.rig.legs.len() {
        let (t, b) = footprints(loco, ch, l, &cx);
        foot_target(loco, ch, l, t, &b, &cx);
    }

    // 5. Body: hug the ground under the feet, lean into acceleration and
    // climbs (SPEC 4.7).
    let (body, origin) = posture(loco, ch, &cx);

    // 6. Ankle goals, and the hips lowered where a leg cannot reach.
    let root = lower_hips(loco, ch, &cx, body, origin);

    // 7. Leg IK.
    ch.pose.locals_mut().copy_from_slice(ch.animated.locals());
    let at = Placement {
        to_char: root.inverse(),
        up: f.up,
        orientation: f.orientation,
        body,
        ground,
        probe: cx.gp.max_step_height.max(1e-4),
        knee_move: KNEE_SWING_SPEED * loco.leg_length * f.dt,
    };
    for (l, leg) in loco.rig.legs.iter().enumerate() {
        solve_leg(loco, ch, l, leg, &at);
    }
    ch.model_space.compute(&loco.model.skeleton, &ch.pose);
    ch.started = true;
}
