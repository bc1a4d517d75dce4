//! The game's half of a character: a kinematic mover that carries the
//! root over the ground. It is what a game's character controller does
//! (footfall only animates; it never decides where a character goes), and
//! it lives here so that the server, the browser viewer predicting its own
//! character and `footfall eval` all move characters with the same code.
//!
//! Like a real controller it does not snap the root to every stair edge:
//! the root's height is the mean ground height over a stride-long window
//! along the direction of travel (exact on planes and slopes, a ramp on
//! stairs). Its velocity changes no faster than a set acceleration, and up
//! follows the [`UpField`] (a planet's radius).

use crate::solver::Input;
use crate::terrain::{Ground, Ray};
use glam::{Quat, Vec3};

/// Which way is up at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UpField {
    /// The same everywhere (unit).
    Fixed(Vec3),
    /// Away from a centre (a planet).
    Radial(Vec3),
}

impl UpField {
    pub fn at(&self, p: Vec3) -> Vec3 {
        match *self {
            UpField::Fixed(up) => up,
            UpField::Radial(c) => (p - c).normalize_or(Vec3::Y),
        }
    }
}

/// Acceleration in leg lengths per second²: a human (0.9 m legs) reaches
/// a 1.4 m/s walk in about a third of a second.
pub const ACCELERATION: f32 = 4.5;

/// A root moving over the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mover {
    /// On the ground (the mean height under the stride window).
    pub position: Vec3,
    /// Character space → world; `orientation * Vec3::Y` is the local up.
    pub orientation: Quat,
    /// Current velocity, character space.
    pub local_velocity: Vec3,
    /// Leg length: the window and the acceleration scale by it.
    pub leg: f32,
}

impl Mover {
    /// A mover standing at `position` (moved onto the ground) facing
    /// `heading` turned so its up is the field's.
    pub fn new(position: Vec3, heading: Quat, leg: f32, ground: &dyn Ground, up: UpField) -> Self {
        let mut m = Self {
            position,
            orientation: heading.normalize(),
            local_velocity: Vec3::ZERO,
            leg,
        };
        let u = up.at(position);
        m.orientation =
            (crate::math::rotation_arc(m.orientation * Vec3::Y, u) * m.orientation).normalize();
        m.position = m.rooted(ground, position, u, m.orientation * Vec3::Z);
        m
    }

    /// Where the mover stands now, as a tick's input (turning at `turn`).
    pub fn input(&self, turn: f32, dt: f32) -> Input {
        Input {
            position: self.position,
            orientation: self.orientation,
            velocity: self.orientation * self.local_velocity,
            angular_speed: turn,
            dt,
        }
    }

    /// Advances by `dt` towards character-space velocity `want` while
    /// turning at `turn` rad/s about up, and returns the solver's input
    /// for the new moment (the velocity from successive positions).
    pub fn step(
        &mut self,
        ground: &dyn Ground,
        up_field: UpField,
        want: Vec3,
        turn: f32,
        dt: f32,
    ) -> Input {
        let max = ACCELERATION * self.leg * dt;
        self.local_velocity += (want - self.local_velocity).clamp_length_max(max);
        let up = self.orientation * Vec3::Y;
        self.orientation = (Quat::from_axis_angle(up, turn * dt) * self.orientation).normalize();
        let guess = self.position + self.orientation * self.local_velocity * dt;
        let new_up = up_field.at(guess);
        self.orientation = (crate::math::rotation_arc(up, new_up) * self.orientation).normalize();
        let travel = self.orientation * self.local_velocity;
        let forward = if travel.length_squared() > 1e-12 {
            travel.normalize()
        } else {
            self.orientation * Vec3::Z
        };
        let next = self.rooted(ground, guess, new_up, forward);
        let velocity = if dt > 0.0 {
            (next - self.position) / dt
        } else {
            Vec3::ZERO
        };
        self.position = next;
        Input {
            position: next,
            orientation: self.orientation,
            velocity,
            angular_speed: turn,
            dt,
        }
    }

    /// `p` moved along `up` to the mean ground height over a window of
    /// one leg length along `forward`.
    fn rooted(&self, ground: &dyn Ground, p: Vec3, up: Vec3, forward: Vec3) -> Vec3 {
        let l = self.leg;
        let (mut sum, mut n) = (0.0f32, 0);
        for k in -2..=2 {
            let q = p + forward * (k as f32 * 0.25 * l);
            let ray = Ray::new(q + up * 2.0 * l, -up, 6.0 * l);
            if let Some(hit) = ground.raycast(&ray) {
                sum += (hit.point - p).dot(up);
                n += 1;
            }
        }
        if n == 0 {
            p
        } else {
            p + up * (sum / n as f32)
        }
    }
}
