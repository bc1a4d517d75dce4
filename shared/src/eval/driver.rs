//! The game's side of an evaluation: a simple character controller that
//! follows a script of commands (move at this velocity, turn at this
//! rate) over the ground and hands the solver what a game would: the
//! root's position on the ground, its orientation with up along the
//! ground's up, the velocity from successive positions, the turn rate.
//!
//! Like a real controller it does not snap the root to every stair edge:
//! the root's height is the mean ground height over a stride-long window
//! along the direction of travel (exact on planes and slopes, a ramp on
//! stairs). Its velocity changes no faster than a set acceleration.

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

/// One scripted command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Velocity in character space (+Z forward, +X left... as the
    /// character faces: `orientation * velocity` is world).
    pub velocity: Vec3,
    /// Turn rate about up, rad/s, positive = left.
    pub turn: f32,
    pub seconds: f32,
    /// Go linearly from the previous command's velocity to this one over
    /// `seconds` instead of switching at once.
    pub ramp: bool,
}

impl Command {
    pub fn hold(velocity: Vec3, turn: f32, seconds: f32) -> Self {
        Self {
            velocity,
            turn,
            seconds,
            ramp: false,
        }
    }

    pub fn ramp(velocity: Vec3, turn: f32, seconds: f32) -> Self {
        Self {
            velocity,
            turn,
            seconds,
            ramp: true,
        }
    }
}

/// A start and a list of commands.
#[derive(Clone, Debug, PartialEq)]
pub struct Script {
    pub start: Vec3,
    pub heading: Quat,
    /// Leg length: the controller's window and acceleration scale by it.
    pub leg: f32,
    pub commands: Vec<Command>,
    /// Already moving at the first command's velocity when the run
    /// starts (a flying start), instead of standing.
    pub flying: bool,
}

impl Script {
    pub fn new(start: Vec3, heading: Quat, leg: f32) -> Self {
        Self {
            start,
            heading,
            leg,
            commands: Vec::new(),
            flying: false,
        }
    }

    /// The same script with a flying start.
    pub fn flying(mut self) -> Self {
        self.flying = true;
        self
    }

    pub fn with(mut self, commands: Vec<Command>) -> Self {
        self.commands = commands;
        self
    }

    pub fn duration(&self) -> f32 {
        self.commands.iter().map(|c| c.seconds).sum()
    }

    /// The commanded velocity and turn rate at time `t`.
    fn command_at(&self, t: f32) -> (Vec3, f32) {
        let mut begin = 0.0;
        let mut before = Vec3::ZERO;
        for c in &self.commands {
            if t < begin + c.seconds {
                let v = if c.ramp {
                    before.lerp(
                        c.velocity,
                        ((t - begin) / c.seconds.max(1e-6)).clamp(0.0, 1.0),
                    )
                } else {
                    c.velocity
                };
                return (v, c.turn);
            }
            begin += c.seconds;
            before = c.velocity;
        }
        self.commands
            .last()
            .map_or((Vec3::ZERO, 0.0), |c| (c.velocity, c.turn))
    }
}

/// Acceleration of the controller in leg lengths per second²: a human
/// (0.9 m legs) reaches a 1.4 m/s walk in about a third of a second.
const ACCELERATION: f32 = 4.5;

/// The controller's state while it follows a script.
pub struct Driver<'a> {
    script: &'a Script,
    ground: &'a dyn Ground,
    up: UpField,
    time: f32,
    position: Vec3,
    orientation: Quat,
    /// Current velocity, character space.
    local_v: Vec3,
}

impl<'a> Driver<'a> {
    pub fn new(script: &'a Script, ground: &'a dyn Ground, up: UpField) -> Self {
        let mut d = Self {
            script,
            ground,
            up,
            time: 0.0,
            position: script.start,
            orientation: script.heading.normalize(),
            local_v: if script.flying {
                script.command_at(0.0).0
            } else {
                Vec3::ZERO
            },
        };
        let u = up.at(d.position);
        d.orientation =
            (crate::math::rotation_arc(d.orientation * Vec3::Y, u) * d.orientation).normalize();
        d.position = d.rooted(d.position, u, d.orientation * Vec3::Z);
        d
    }

    pub fn time(&self) -> f32 {
        self.time
    }

    pub fn finished(&self) -> bool {
        self.time >= self.script.duration()
    }

    /// Where the controller stands now, as the first tick's input.
    pub fn input(&self, dt: f32) -> Input {
        Input {
            position: self.position,
            orientation: self.orientation,
            velocity: self.orientation * self.local_v,
            angular_speed: self.script.command_at(self.time).1,
            dt,
        }
    }

    /// Advances by `dt` and returns the solver's input for the new
    /// moment.
    pub fn step(&mut self, dt: f32) -> Input {
        let (want, turn) = self.script.command_at(self.time);
        let max = ACCELERATION * self.script.leg * dt;
        self.local_v += (want - self.local_v).clamp_length_max(max);
        let up = self.orientation * Vec3::Y;
        self.orientation = (Quat::from_axis_angle(up, turn * dt) * self.orientation).normalize();
        let guess = self.position + self.orientation * self.local_v * dt;
        let new_up = self.up.at(guess);
        self.orientation = (crate::math::rotation_arc(up, new_up) * self.orientation).normalize();
        let travel = self.orientation * self.local_v;
        let forward = if travel.length_squared() > 1e-12 {
            travel.normalize()
        } else {
            self.orientation * Vec3::Z
        };
        let next = self.rooted(guess, new_up, forward);
        let velocity = if dt > 0.0 {
            (next - self.position) / dt
        } else {
            Vec3::ZERO
        };
        self.position = next;
        self.time += dt;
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
    fn rooted(&self, p: Vec3, up: Vec3, forward: Vec3) -> Vec3 {
        let l = self.script.leg;
        let (mut sum, mut n) = (0.0f32, 0);
        for k in -2..=2 {
            let q = p + forward * (k as f32 * 0.25 * l);
            let ray = Ray::new(q + up * 2.0 * l, -up, 6.0 * l);
            if let Some(hit) = self.ground.raycast(&ray) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{shapes, Plane};

    #[test]
    fn follows_a_slope_and_accelerates_smoothly() {
        let slope = shapes::slope(20.0, 10.0, 20.0).unwrap();
        let script = Script::new(Vec3::new(0.0, 0.0, 1.0), Quat::IDENTITY, 1.0)
            .with(vec![Command::hold(Vec3::Z, 0.0, 3.0)]);
        let mut d = Driver::new(&script, &slope, UpField::Fixed(Vec3::Y));
        let mut last = d.input(0.0);
        while !d.finished() {
            let i = d.step(1.0 / 60.0);
            assert!((i.velocity - last.velocity).length() < 4.5 / 60.0 * 1.5 + 1e-3);
            last = i;
        }
        // Three seconds at ~1 m/s from z = 1: on the incline, at its height.
        let z = last.position.z;
        assert!((3.5..4.1).contains(&z), "{z}");
        assert!((last.position.y - z * 20f32.to_radians().tan()).abs() < 1e-3);
    }

    #[test]
    fn stays_on_a_planet_with_up_along_the_radius() {
        let c = Vec3::new(0.0, -10.0, 0.0);
        let planet = shapes::sphere(c, 10.0).unwrap();
        let script = Script::new(Vec3::ZERO, Quat::IDENTITY, 1.0).with(vec![Command::hold(
            Vec3::Z * 2.0,
            0.3,
            10.0,
        )]);
        let mut d = Driver::new(&script, &planet, UpField::Radial(c));
        while !d.finished() {
            let i = d.step(1.0 / 60.0);
            let r = (i.position - c).length();
            assert!((r - 10.0).abs() < 0.01, "{r}");
            let up = i.orientation * Vec3::Y;
            assert!(up.angle_between(i.position - c) < 1e-3);
        }
        assert!((d.position - Vec3::ZERO).length() > 5.0);
    }

    #[test]
    fn ramps_and_stops() {
        let floor = Plane::horizontal(0.0).unwrap();
        let script = Script::new(Vec3::ZERO, Quat::IDENTITY, 1.0).with(vec![
            Command::ramp(Vec3::Z * 2.0, 0.0, 2.0),
            Command::hold(Vec3::ZERO, 0.0, 2.0),
        ]);
        let mut d = Driver::new(&script, &floor, UpField::Fixed(Vec3::Y));
        let mut peak = 0.0f32;
        let mut last = d.input(0.0);
        while !d.finished() {
            last = d.step(1.0 / 60.0);
            peak = peak.max(last.velocity.z);
        }
        assert!((peak - 2.0).abs() < 0.1, "{peak}");
        assert!(last.velocity.length() < 1e-4);
    }
}
