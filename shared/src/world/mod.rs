//! A world: terrain, the character assets in it and the characters
//! walking on it, each moved by its controller and animated by the solver.
//!
//! This is the game around the solver, kept here (pure, deterministic,
//! no threads) so that the server's authoritative worlds, the browser's
//! offline world and its prediction of the visitor's own character all
//! run the same code: from the same start and the same inputs they reach
//! the same state bit for bit.
//!
//! A tick is one [`step_agent`] per agent — controller, mover, solver —
//! each depending only on that agent, the assets and the ground, so the
//! agents may be stepped in any order or in parallel with the same result
//! ([`World::step_with`] lets a server choose).

pub mod controller;
pub mod demo;
pub mod mover;
pub mod moves;
pub mod predict;
pub mod terrain;

pub use controller::{Controller, Path, Player, PlayerInput, Steering, Wander};
pub use mover::{Mover, UpField};
pub use moves::MoveQueue;
pub use predict::Prediction;
pub use terrain::TerrainSpec;

use crate::solver::{tick, Character, Input, Locomotion};
use crate::terrain::Ground;
use crate::Error;
use glam::{Quat, Vec3};
use std::sync::Arc;

/// The most characters one world holds.
pub const MAX_AGENTS: usize = 10_000;

/// One character in a world.
#[derive(Clone, Debug)]
pub struct Agent {
    /// Unique in its world, never reused.
    pub id: u32,
    /// Index into [`World::models`].
    pub model: usize,
    pub controller: Controller,
    pub mover: Mover,
    pub character: Character,
    /// The solver's input of the last move.
    pub input: Input,
}

/// Terrain, assets and characters.
pub struct World {
    terrain: TerrainSpec,
    ground: Box<dyn Ground>,
    up: UpField,
    models: Vec<Arc<Locomotion>>,
    agents: Vec<Agent>,
    next_id: u32,
    tick: u64,
}

impl World {
    pub fn new(terrain: TerrainSpec) -> Result<Self, Error> {
        let (ground, up) = terrain.build()?;
        Ok(Self {
            terrain,
            ground,
            up,
            models: Vec::new(),
            agents: Vec::new(),
            next_id: 1,
            tick: 0,
        })
    }

    pub fn terrain(&self) -> &TerrainSpec {
        &self.terrain
    }

    pub fn ground(&self) -> &dyn Ground {
        self.ground.as_ref()
    }

    pub fn up(&self) -> UpField {
        self.up
    }

    /// Ticks stepped so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    pub fn models(&self) -> &[Arc<Locomotion>] {
        &self.models
    }

    /// The slot of `loco`, adding it if it is new (the same `Arc` is one
    /// slot).
    pub fn add_model(&mut self, loco: Arc<Locomotion>) -> usize {
        if let Some(i) = self.models.iter().position(|m| Arc::ptr_eq(m, &loco)) {
            return i;
        }
        self.models.push(loco);
        self.models.len() - 1
    }

    /// The characters, in order of id.
    pub fn agents(&self) -> &[Agent] {
        &self.agents
    }

    pub fn agent(&self, id: u32) -> Option<&Agent> {
        self.agents
            .binary_search_by_key(&id, |a| a.id)
            .ok()
            .map(|i| &self.agents[i])
    }

    pub fn agent_mut(&mut self, id: u32) -> Option<&mut Agent> {
        self.agents
            .binary_search_by_key(&id, |a| a.id)
            .ok()
            .map(|i| &mut self.agents[i])
    }

    /// Places a character of model slot `model` at `position` (moved onto
    /// the ground), facing `heading`, standing. Returns its id.
    pub fn spawn(
        &mut self,
        model: usize,
        position: Vec3,
        heading: Quat,
        controller: Controller,
    ) -> Result<u32, Error> {
        let loco = self.models.get(model).ok_or_else(|| {
            Error::invalid(format!(
                "no model slot {model} (the world has {})",
                self.models.len()
            ))
        })?;
        if self.agents.len() >= MAX_AGENTS {
            return Err(Error::invalid(format!(
                "a world holds at most {MAX_AGENTS} characters"
            )));
        }
        if !(position.is_finite() && heading.is_finite()) {
            return Err(Error::invalid(format!(
                "a character's position and heading must be finite, got {position} and {heading}"
            )));
        }
        let mover = Mover::new(
            position,
            heading,
            loco.leg_length,
            self.ground.as_ref(),
            self.up,
        );
        let character = Character::new(loco)?;
        let id = self.next_id;
        self.next_id = self
            .next_id
            .checked_add(1)
            .ok_or_else(|| Error::invalid("character ids are exhausted"))?;
        let input = mover.input(0.0, 0.0);
        self.agents.push(Agent {
            id,
            model,
            controller,
            mover,
            character,
            input,
        });
        Ok(id)
    }

    /// Removes character `id`; false if there is none.
    pub fn remove(&mut self, id: u32) -> bool {
        match self.agents.binary_search_by_key(&id, |a| a.id) {
            Ok(i) => {
                self.agents.remove(i);
                true
            }
            Err(_) => false,
        }
    }

    /// Sets a player character's input (clamped to what it can do).
    pub fn set_input(&mut self, id: u32, input: PlayerInput) -> Result<(), Error> {
        let legs: Vec<f32> = self.models.iter().map(|m| m.leg_length).collect();
        let agent = self
            .agent_mut(id)
            .ok_or_else(|| Error::invalid(format!("no character {id}")))?;
        match &mut agent.controller {
            Controller::Player(p) => {
                p.held = input.clamped(legs[agent.model]);
                Ok(())
            }
            other => Err(Error::invalid(format!(
                "character {id} is driven by its '{}' controller, not by a player",
                other.kind()
            ))),
        }
    }

    /// Queues numbered moves for a player character ([`moves`]); returns
    /// how many were new.
    pub fn queue_moves(
        &mut self,
        id: u32,
        first: u64,
        moves: &[PlayerInput],
    ) -> Result<usize, Error> {
        let agent = self
            .agent_mut(id)
            .ok_or_else(|| Error::invalid(format!("no character {id}")))?;
        match &mut agent.controller {
            Controller::Player(p) => p.moves.push(first, moves),
            other => Err(Error::invalid(format!(
                "character {id} is driven by its '{}' controller, not by a player",
                other.kind()
            ))),
        }
    }

    /// One tick, with the caller choosing how the agents are visited:
    /// `each` receives every agent and the per-agent step (controller,
    /// mover, solver — [`step_agent`]) and must apply the step to each
    /// agent exactly once, in any order or on any number of threads (the
    /// steps are independent, so the result is the same). The library has
    /// no threads; a server passes a parallel iterator here.
    pub fn step_with(
        &mut self,
        dt: f32,
        each: impl FnOnce(&mut [Agent], &(dyn Fn(&mut Agent) + Sync)),
    ) {
        let (models, ground, up) = (&self.models, self.ground.as_ref(), self.up);
        let one = move |a: &mut Agent| step_agent(models, ground, up, a, dt);
        each(&mut self.agents, &one);
        self.tick += 1;
    }

    /// A whole tick on one thread.
    pub fn step(&mut self, dt: f32) {
        self.step_with(dt, |agents, one| agents.iter_mut().for_each(one));
    }
}

/// One agent's tick: its controller decides, its mover moves, and the
/// solver animates it on the new move.
pub fn step_agent(
    models: &[Arc<Locomotion>],
    ground: &dyn Ground,
    up: UpField,
    agent: &mut Agent,
    dt: f32,
) {
    agent.input = match &mut agent.controller {
        Controller::Player(p) if p.moves.in_use() => {
            player_moves(p, &mut agent.mover, ground, up, dt)
        }
        c => {
            let (want, turn) = c.desire(&agent.mover, dt);
            agent.mover.step(ground, up, want, turn, dt)
        }
    };
    if let Some(loco) = models.get(agent.model) {
        tick(loco, &mut agent.character, &agent.input, ground);
    }
}

/// A predicting player's tick: the moves due now (none, one, or a few
/// to catch up), or the server's own "stand still" once the client has
/// gone quiet. The solver's input is the mover after the last of them.
fn player_moves(
    p: &mut Player,
    mover: &mut Mover,
    ground: &dyn Ground,
    up: UpField,
    dt: f32,
) -> Input {
    match p.moves.due() {
        moves::Due::Client(n) => {
            let mut input = None;
            for _ in 0..n {
                if let Some(m) = p.moves.pop() {
                    let i = moves::apply(mover, ground, up, m, dt);
                    p.last_turn = i.angular_speed;
                    input = Some(i);
                }
            }
            input.unwrap_or_else(|| mover.input(p.last_turn, dt))
        }
        moves::Due::Starved => {
            p.last_turn = 0.0;
            moves::apply(mover, ground, up, PlayerInput::default(), dt)
        }
    }
}
