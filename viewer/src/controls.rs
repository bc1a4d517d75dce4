//! Keyboard steering of the visitor's character: W/S walk forward and back
//! along its heading, A/D turn it left and right. The result is the
//! protocol's input (world velocity, turn rate), sent to the server or
//! given to the offline world.

use footfall::world::PlayerInput;
use glam::{Quat, Vec3};

/// Turning rate with A or D held, rad/s.
pub const TURN_RATE: f32 = 1.8;

/// Which of the steering keys are down.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Keys {
    pub forward: bool,
    pub back: bool,
    pub left: bool,
    pub right: bool,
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
        let along = (self.forward as i8 - self.back as i8) as f32;
        let along = if along < 0.0 { 0.5 * along } else { along };
        let forward = orientation * Vec3::Z;
        let up = orientation * Vec3::Y;
        // Level with the ground the character stands on.
        let forward = (forward - up * forward.dot(up)).normalize_or_zero();
        PlayerInput {
            velocity: forward * along * speed,
            turn: (self.left as i8 - self.right as i8) as f32 * TURN_RATE,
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
}
