//! Keyboard and gamepad steering of the visitor's character: W/S (or the
//! left stick up and down) walk forward and back along its heading, A/D
//! (the stick left and right) turn it left and right. The result is the
//! protocol's input (world velocity, turn rate), sent to the server or
//! given to the offline world.

use footfall::world::PlayerInput;
use glam::{Quat, Vec3};

/// Turning rate with A or D held, rad/s.
pub const TURN_RATE: f32 = 1.8;

/// Stick deflection (of 1) below which a gamepad's stick counts as
/// centred: worn sticks rest a little off centre.
pub const DEAD_ZONE: f32 = 0.15;

/// Steps a stick's deflection is rounded to, so that jitter in its last
/// digits does not count as a new input every frame.
const STICK_STEPS: f32 = 32.0;

/// Which of the steering keys are down, and a gamepad's left stick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Keys {
    pub forward: bool,
    pub back: bool,
    pub left: bool,
    pub right: bool,
    /// The stick: forward (+1 pushed fully up, −1 down) and turn (+1
    /// fully left), added to the keys'; zero without a pad.
    pub stick: Stick,
}

/// An analogue steering input, each axis in `[-1, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stick {
    pub forward: f32,
    pub turn: f32,
}

impl Stick {
    /// A standard-mapping gamepad's left stick from its `axes` (axis 0:
    /// −1 left … +1 right, axis 1: −1 up … +1 down): up walks forward,
    /// left turns left. Inside the dead zone it is centred; beyond, the
    /// deflection is rescaled to start from zero at the zone's edge.
    pub fn from_axes(axes: &[f64]) -> Self {
        let axis = |i: usize| {
            let v = axes.get(i).copied().unwrap_or(0.0) as f32;
            if !v.is_finite() || v.abs() < DEAD_ZONE {
                return 0.0;
            }
            let v = (v.abs() - DEAD_ZONE) / (1.0 - DEAD_ZONE) * v.signum();
            (v.clamp(-1.0, 1.0) * STICK_STEPS).round() / STICK_STEPS
        };
        Self {
            forward: -axis(1),
            turn: -axis(0),
        }
    }
}

impl Keys {
    /// Records a key event (`code` as KeyboardEvent.code gives it); false
    /// for keys that do not steer.
    pub fn set(&mut self, code: &str, down: bool) -> bool {
        let k = match code {
            "KeyW" | "ArrowUp" => &mut self.forward,
            "KeyS" | "ArrowDown" => &mut self.back,
            "KeyA" | "ArrowLeft" => &mut self.left,
            "KeyD" | "ArrowRight" => &mut self.right,
            _ => return false,
        };
        *k = down;
        true
    }

    /// The input for a character facing `orientation` (character +Z is its
    /// forward) walking at `speed`: backwards at half speed.
    pub fn input(&self, orientation: Quat, speed: f32) -> PlayerInput {
        let along = (self.forward as i8 - self.back as i8) as f32 + self.stick.forward;
        let along = along.clamp(-1.0, 1.0);
        let along = if along < 0.0 { 0.5 * along } else { along };
        let forward = orientation * Vec3::Z;
        let up = orientation * Vec3::Y;
        // Level with the ground the character stands on.
        let forward = (forward - up * forward.dot(up)).normalize_or_zero();
        PlayerInput {
            velocity: forward * along * speed,
            turn: ((self.left as i8 - self.right as i8) as f32 + self.stick.turn).clamp(-1.0, 1.0)
                * TURN_RATE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn w_walks_along_the_heading_and_a_turns_left() {
        let mut k = Keys::default();
        assert!(!k.set("KeyQ", true));
        assert_eq!(k.input(Quat::IDENTITY, 1.2), PlayerInput::default());
        k.set("KeyW", true);
        let heading = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let i = k.input(heading, 1.2);
        assert!(
            (i.velocity - Vec3::new(1.2, 0.0, 0.0)).length() < 1e-5,
            "{}",
            i.velocity
        );
        k.set("KeyW", false);
        k.set("KeyS", true);
        k.set("KeyA", true);
        let i = k.input(Quat::IDENTITY, 1.2);
        assert!((i.velocity - Vec3::new(0.0, 0.0, -0.6)).length() < 1e-5);
        assert_eq!(i.turn, TURN_RATE);
    }

    #[test]
    fn the_left_stick_steers_like_the_keys_and_in_between() {
        // Centred, or resting a little off centre: nothing.
        assert_eq!(Stick::from_axes(&[]), Stick::default());
        assert_eq!(Stick::from_axes(&[0.1, -0.12, 0.9]), Stick::default());
        // Fully up is W, fully left is A, fully down is S.
        let up = Keys {
            stick: Stick::from_axes(&[0.0, -1.0]),
            ..Keys::default()
        };
        let w = Keys {
            forward: true,
            ..Keys::default()
        };
        let heading = Quat::from_rotation_y(0.7);
        assert_eq!(up.input(heading, 1.2), w.input(heading, 1.2));
        let left = Keys {
            stick: Stick::from_axes(&[-1.0, 0.0]),
            ..Keys::default()
        };
        assert_eq!(left.input(heading, 1.2).turn, TURN_RATE);
        let down = Keys {
            stick: Stick::from_axes(&[0.0, 1.0]),
            ..Keys::default()
        };
        let s = Keys {
            back: true,
            ..Keys::default()
        };
        assert_eq!(down.input(heading, 1.2), s.input(heading, 1.2));
        // Half way past the dead zone: half speed, a gentle right turn.
        let half = Keys {
            stick: Stick::from_axes(&[0.575, -0.575]),
            ..Keys::default()
        };
        let i = half.input(Quat::IDENTITY, 1.2);
        assert!((i.velocity.z - 0.6).abs() < 0.02, "{}", i.velocity);
        assert!((i.turn + 0.5 * TURN_RATE).abs() < 0.05, "{}", i.turn);
        // Keys and stick together never go beyond full.
        let both = Keys {
            forward: true,
            stick: Stick::from_axes(&[0.0, -1.0]),
            ..Keys::default()
        };
        assert_eq!(both.input(Quat::IDENTITY, 1.2).velocity.z, 1.2);
        // Jitter in the last digits is the same input.
        assert_eq!(
            Stick::from_axes(&[0.5, 0.5]),
            Stick::from_axes(&[0.5001, 0.4999])
        );
    }
}
