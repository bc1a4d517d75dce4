//! Step 5 (SPEC 4.7): the body hugging the ground under the feet and
//! leaning into acceleration and climbs.

use super::{frame::Frame, locomotion::Locomotion, state::Character, tick::TickContext};
use crate::body::{ground_normal, hug_rotation, lean_rotation};
use glam::{Quat, Vec3};

/// Time constant (s) of the climb the cadence follows.
const CLIMB_SMOOTHING: f32 = 0.5;
/// Footprints must spread this far (RMS, leg lengths) along the travel for
/// their slope to count in full for the climb lean.
const CLIMB_SPREAD: f32 = 0.2;

/// Step 5: the body's orientation (hugged, leaned) and where its root
/// goes, from the footprints and the motion.
pub(super) fn posture(loco: &Locomotion, ch: &mut Character, cx: &TickContext) -> (Quat, Vec3) {
    let Frame {
        dt,
        orientation,
        up,
        flat_v,
        accel,
        ..
    } = cx.frame;
    let origin = cx.origin;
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
    (body, origin)
}

/// The acceleration the cycles can follow: a game may change velocity in
/// one tick, but no step is planned or leaned for beyond this.
#[inline]
pub(super) fn lean_accel_of(accel: Vec3, loco: &Locomotion) -> Vec3 {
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
