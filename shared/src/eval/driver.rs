//! The game's side of an evaluation: a simple character controller that
//! follows a script of commands (move at this velocity, turn at this
//! rate) over the ground and hands the solver what a game would: the
//! root's position on the ground, its orientation with up along the
//! ground's up, the velocity from successive positions, the turn rate.
//!
//! The moving itself (acceleration, following the ground, up along the
//! up field) is [`Mover`]'s, the same one the server's worlds use.

pub use crate::world::UpField;

use crate::solver::Input;
use crate::terrain::Ground;
use crate::world::Mover;
use glam::{Quat, Vec3};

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

/// The controller's state while it follows a script.
pub struct Driver<'a> {
    script: &'a Script,
    ground: &'a dyn Ground,
    up: UpField,
    time: f32,
    mover: Mover,
}

impl<'a> Driver<'a> {
    pub fn new(script: &'a Script, ground: &'a dyn Ground, up: UpField) -> Self {
        let mut mover = Mover::new(script.start, script.heading, script.leg, ground, up);
        if script.flying {
            mover.local_velocity = script.command_at(0.0).0;
        }
        Self {
            script,
            ground,
            up,
            time: 0.0,
            mover,
        }
    }

    pub fn time(&self) -> f32 {
        self.time
    }

    pub fn finished(&self) -> bool {
        self.time >= self.script.duration()
    }

    /// Where the controller stands now, as the first tick's input.
    pub fn input(&self, dt: f32) -> Input {
        self.mover.input(self.script.command_at(self.time).1, dt)
    }

    /// Advances by `dt` and returns the solver's input for the new
    /// moment.
    pub fn step(&mut self, dt: f32) -> Input {
        let (want, turn) = self.script.command_at(self.time);
        let input = self.mover.step(self.ground, self.up, want, turn, dt);
        self.time += dt;
        input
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
        assert!((d.mover.position - Vec3::ZERO).length() > 5.0);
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
