//! The tick's input made safe: non-finite values replaced, `dt` clamped,
//! and what the stages derive from it (the character's up, its velocity
//! along the ground and its acceleration).

use super::state::{Character, Input};
use glam::{Quat, Vec3};

/// Most seconds one tick may advance: a hitch is not allowed to teleport
/// the gait.
const MAX_DT: f32 = 0.25;

/// One tick's input made safe: non-finite values replaced (by the last
/// position, identity, zero), `dt` clamped to `[0, MAX_DT]`.
#[derive(Clone, Copy)]
pub(super) struct Frame {
    pub(super) dt: f32,
    pub(super) position: Vec3,
    pub(super) orientation: Quat,
    pub(super) velocity: Vec3,
    pub(super) angular: f32,
    pub(super) up: Vec3,
    /// Velocity in the ground plane (up component removed).
    pub(super) flat_v: Vec3,
    /// Change of `flat_v` per second since the last tick.
    pub(super) accel: Vec3,
}

/// The frame of `input`; keeps this tick's ground velocity in `ch` for
/// the next tick's acceleration.
pub(super) fn frame(ch: &mut Character, input: &Input) -> Frame {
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
