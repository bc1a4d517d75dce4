//! Step 4b (SPEC 4.3, 4.4): one leg's foot turned to the ground and out of
//! the clip's floor, and its foot base's target: on the footprint, along
//! the step path between footprints, or coming down onto one.

use super::{
    foot_base::{animated_base, FootEnds},
    frame::Frame,
    gait::{leg_blend, trajectory, LegBlend},
    locomotion::Locomotion,
    state::{Character, LegPhase, LegView},
    tick::TickContext,
};
use crate::{
    ik::pitch_out_of_floor,
    step_path::{bounded_reach, clearance, descent_drop, flight_point, FlightEnds, FootInFlight},
};
use glam::{Quat, Vec3};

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
/// (RobotExpressive's flat_native, measured before the analysis capped
/// its contact band (`AnalysisOptions::contact_height`): fidelity 1.22° →
/// 1.14° and pop 13.3° → 9.1° at 0.3; at 0.1/0.2/0.4/0.5/0.75/1 fidelity
/// 1.19/1.16/1.14/1.15/1.26/1.44°, pop 11.6/9.8/10.3/11.5/14.6/17.7°).
const ROLL_PITCH_KEPT: f32 = 0.3;

/// Step 4b for leg `l` at cycle time `t`, after `footprints` has set its
/// phase and footprints.
pub(super) fn foot_target(
    loco: &Locomotion,
    ch: &mut Character,
    l: usize,
    t: f32,
    b: &LegBlend,
    cx: &TickContext,
) {
    let Frame {
        orientation, up, ..
    } = cx.frame;
    let TickContext {
        ground, root, gp, ..
    } = *cx;
    let leg = &loco.rig.legs[l];
    let view = &mut ch.legs[l];
    let phase = view.phase;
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
    let progress = view.progress;
    // In flight, the leg first lifts the foot out of the clip's floor
    // (`floor_lift`), growing after liftoff and fading before the strike
    // as the turn below did; the turn kept from the roll fades out as
    // the lift grows. Where the lift cannot be had, the foot is turned
    // out of the floor about its ankle, as in the roll.
    let rolls = b.liftoff - b.lift > 1e-4;
    let kept = if rolls { ROLL_PITCH_KEPT } else { 0.0 };
    let grow = smoothstep(0.0, PITCH_FADE, progress);
    let out = 1.0 - smoothstep(1.0 - PITCH_FADE, 1.0, progress);
    let lifted = if phase == LegPhase::Flight {
        super::floor_lift::lift_out_of_floor(loco, ch, l, grow * out, b.foot)
    } else {
        None
    };
    let view = &mut ch.legs[l];
    let foot = orientation * b.foot;
    // The foot turned to the ground, once per tick: the flight's
    // clearance probes it, the ankle goal (`reach`) is turned by it
    // and the leg solve tilts the foot by it.
    let turn = foot_turn(loco, view, foot, up);
    ch.foot_turn[l] = turn;
    // In flight, where the leg could not lift it (above), an end of
    // the animated foot under the clip's own floor is turned out of it
    // about the ankle, within what the tilt to the ground leaves of the
    // max foot rotation; what is still under is raised (the clearance).
    // The turn fades in after liftoff and out before the strike, so
    // the foot does not flip as it leaves or meets the ground.
    // Rolling off (lift → liftoff) too: clips roll the foot about a
    // point behind the toe tip and push the tip through the floor
    // (RobotExpressive's by up to 0.08 leg), and raising the foot out
    // bends a nearly straight knee by tens of degrees. Turned, the
    // foot is set on its footprint by its turned base (in `reach`), so the
    // end that touches stays where it touches: the turn rolls the foot
    // about it instead of sliding it. Faded over the second half of
    // the roll to the share kept through liftoff (held whole to
    // liftoff, the pinned toe pulls the ankle back out of the leg's
    // reach as the body walks on), from which the swing's grows; a
    // foot with no roll starts its swing unturned.
    let fade = match phase {
        LegPhase::Flight if lifted.is_some() => kept * (1.0 - grow) * out,
        LegPhase::Flight => (kept + (1.0 - kept) * grow) * out,
        LegPhase::Lifting if rolls => {
            let u = ((t - b.lift) / (b.liftoff - b.lift)).clamp(0.0, 1.0);
            1.0 - (1.0 - ROLL_PITCH_KEPT) * smoothstep(1.0 - ROLL_PITCH_FADE, 1.0, u)
        }
        _ => 0.0,
    };
    let pitch = if fade <= 0.0 {
        Quat::IDENTITY
    } else {
        let FootEnds { ankle, heel, toe } = ch.foot_ends[l];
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
            // (Lifted out of the clip's floor, the base goes with it.)
            let on_path =
                flight_point(&ends, up, shape, s) + orientation * lifted.unwrap_or(Vec3::ZERO);
            // Down a long descent the line between the footprints runs
            // above the body: the foot follows its animation down
            // instead of rising to the hips (`step_path::descent`).
            let base = animated_base(&ch.foot_ends[l], leg, b.foot);
            let animated = root.transform_point3(base) - up * ch.lowering;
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
            let (probe_base, turned, hang) = flight_extent(&ch.foot_ends[l], base, pitch);
            let probe = FootInFlight {
                base: on_path + turn * (orientation * probe_base),
                foot: turn * (orientation * turned),
                ahead,
                hang,
                min_reach_ahead: 0.25 * loco.leg_length,
                look_ahead: 1.0 - smoothstep(0.5, 0.9, s),
            };
            // The margin fades out at both ends, where the animator's
            // foot meets the ground, and is never more than the clearance
            // the clip gives the foot over its own floor: it is for ground
            // the animator did not see, and a swing the clip brings down
            // to skim its floor before the strike (RobotExpressive's
            // Walking, its heel at the floor a fifth of a flight early),
            // lifted to the margin, bent a nearly straight knee.
            let animated_clearance = base.y - hang - loco.rig.ground_height;
            let margin = (FLIGHT_MARGIN * loco.leg_length * (std::f32::consts::PI * s).sin())
                .min(animated_clearance.max(0.0));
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
            let base = animated_base(&ch.foot_ends[l], leg, b.foot);
            let (probe_base, turned, hang) = flight_extent(&ch.foot_ends[l], base, Quat::IDENTITY);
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
/// it), all with the foot turned by `pitch` about the ankle. `base` is
/// the foot's animated base ([`animated_base`]).
fn flight_extent(ends: &FootEnds, base: Vec3, pitch: Quat) -> (Vec3, Vec3, f32) {
    let heel = ends.turned(pitch, ends.heel);
    let toe = ends.turned(pitch, ends.toe);
    let level = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    (
        level(heel - base),
        level(toe - heel),
        base.y - heel.y.min(toe.y),
    )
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
