//! `?offline`: the demo world run in the browser, no server. The same
//! `footfall::world` code the server runs, stepped at a fixed 60 Hz from
//! the page's animation frames, plus the visitor's own character.

use crate::assets::Asset;
use footfall::{
    eval::Scale,
    wire::CharacterFrame,
    world::{demo, Controller, PlayerInput, World},
    Error,
};
use glam::{Quat, Vec3};

/// The offline world's tick, seconds.
pub const DT: f64 = 1.0 / 60.0;

/// At most this many ticks per animation frame: after a long pause (a
/// hidden tab) the world skips time rather than freezing the page.
pub const MAX_STEPS: u32 = 5;

/// Where the visitor's character starts: open floor near the middle.
pub const PLAYER_START: Vec3 = Vec3::new(-1.5, 0.0, 1.5);

pub struct Offline {
    pub world: World,
    /// The assets, by model slot (the slot is the asset key).
    pub assets: Vec<Asset>,
    pub player: u32,
    pub player_speed: f32,
    accumulator: f64,
}

impl Offline {
    /// The demo world (seed 0, as the server's world 1) and a player biped.
    pub fn new() -> Result<Self, Error> {
        let (mut world, slots) = demo::world(0)?;
        let mut assets = Vec::new();
        for (i, loco) in world.models().iter().enumerate() {
            let name = slots
                .iter()
                .find(|s| s.1 == i)
                .map_or("model", |s| s.0.as_str());
            assets.push(Asset::new(name, loco.clone())?);
        }
        let biped = slots
            .iter()
            .find(|s| s.0 == "biped")
            .map(|s| s.1)
            .ok_or_else(|| Error::Invalid("the demo world has no biped".into()))?;
        let player = world.spawn(biped, PLAYER_START, Quat::IDENTITY, Controller::player())?;
        let player_speed = Scale::of(&world.models()[biped])?.walk_speed();
        Ok(Self {
            world,
            assets,
            player,
            player_speed,
            accumulator: 0.0,
        })
    }

    /// Advances by `elapsed` seconds of real time in whole ticks; returns
    /// the number of ticks stepped.
    pub fn advance(&mut self, elapsed: f64) -> u32 {
        self.accumulator = (self.accumulator + elapsed.max(0.0)).min(MAX_STEPS as f64 * DT);
        let mut n = 0;
        while self.accumulator >= DT {
            self.world.step(DT as f32);
            self.accumulator -= DT;
            n += 1;
        }
        n
    }

    pub fn set_input(&mut self, input: PlayerInput) -> Result<(), Error> {
        self.world.set_input(self.player, input)
    }

    /// Every character's state, as the stream would deliver it: (id, asset
    /// key, state) into `out`, reusing its buffers.
    pub fn states(&self, out: &mut Vec<(u32, u32, CharacterFrame)>) {
        out.resize_with(self.world.agents().len(), Default::default);
        for (o, a) in out.iter_mut().zip(self.world.agents()) {
            o.0 = a.id;
            o.1 = a.model as u32;
            o.2.capture_into(&a.character);
        }
    }

    pub fn player_position(&self) -> Option<Vec3> {
        self.world.agent(self.player).map(|a| a.mover.position)
    }

    pub fn player_orientation(&self) -> Quat {
        self.world
            .agent(self.player)
            .map_or(Quat::IDENTITY, |a| a.mover.orientation)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controls::Keys;

    /// Holding W for a second walks the visitor's character forward; the
    /// accumulator steps whole ticks and caps a long pause.
    #[test]
    fn w_walks_the_player_and_ticks_are_fixed() {
        let mut o = Offline::new().unwrap();
        assert_eq!(o.advance(0.5 * DT), 0);
        assert_eq!(o.advance(0.5 * DT + 1e-9), 1);
        assert_eq!(o.advance(10.0), MAX_STEPS);
        let start = o.player_position().unwrap();
        let mut keys = Keys::default();
        keys.set("KeyW", true);
        for _ in 0..60 {
            let input = keys.input(o.player_orientation(), o.player_speed);
            o.set_input(input).unwrap();
            o.advance(DT);
        }
        let moved = o.player_position().unwrap() - start;
        assert!(moved.z > 0.5, "walked {moved}");
        let mut states = Vec::new();
        o.states(&mut states);
        assert_eq!(states.len(), o.world.agents().len());
        assert!(states.iter().any(|s| s.0 == o.player));
    }
}
