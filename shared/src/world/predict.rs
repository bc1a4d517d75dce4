//! Client-side prediction of one's own character, and reconciliation with
//! the server's word.
//!
//! The client does not wait for the server to see its input: each tick it
//! applies the player's input to its own copy of the character's
//! [`Mover`] ([`moves::apply`], the server's own code), animates it with
//! the solver, draws it, and sends the move, numbered. The server applies
//! the same moves to its authoritative mover and echoes "after move `n`
//! the mover is `M`". Reconciling ([`Prediction::reconcile`]) then means:
//! forget moves up to `n`, restart from `M`, and replay the younger moves
//! (the ones the server has not seen yet) on it. Both sides run the same
//! deterministic code on the same terrain, so the replay lands where the
//! prediction already was: the correction is float noise, whatever the
//! latency. It is only large when the two really disagree — the server
//! stood the character still while the client was silent, a move was
//! refused — and then it is not snapped: the drawn root keeps an offset
//! that fades out over [`SMOOTHING`] seconds, so the feet (solved on
//! the drawn root) stay planted.
//!
//! Only the mover is replayed; the solver runs once per tick on the
//! corrected mover, as the server's does. So a replay is a handful of
//! raycasts per pending move, cheap even at 200 ms of latency.

use super::mover::{Mover, UpField};
use super::moves;
use super::PlayerInput;
use crate::solver::{tick, Character, Locomotion};
use crate::terrain::Ground;
use crate::Error;
use glam::Vec3;
use std::collections::VecDeque;
use std::sync::Arc;

/// Moves remembered for replay: four seconds at 60 Hz. A server further
/// behind than that is not predicted across; the client adopts its word.
pub const LOG: usize = 240;

/// Time constant of the fade of a visible correction, seconds.
pub const SMOOTHING: f32 = 0.1;

/// Corrections larger than this many leg lengths are a teleport (a
/// respawn, a long outage): taken at once, not faded.
pub const SNAP_LEGS: f32 = 2.0;

#[derive(Clone, Copy, Debug)]
struct Logged {
    seq: u64,
    mv: PlayerInput,
    /// The predicted mover after this move.
    after: Mover,
}

/// What one reconciliation found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Correction {
    /// The server's last applied move.
    pub seq: u64,
    /// How far the predicted position after that move was from the
    /// server's (`None` when the move is no longer, or not yet, in the
    /// log).
    pub error: Option<f32>,
    /// How far the current predicted position moved (after the replay of
    /// the younger moves).
    pub shift: f32,
    /// Moves replayed.
    pub replayed: usize,
}

/// The predicted state of one's own character.
pub struct Prediction {
    loco: Arc<Locomotion>,
    mover: Mover,
    character: Character,
    next: u64,
    log: VecDeque<Logged>,
    /// Drawn root minus predicted mover: a correction being faded out.
    offset: Vec3,
}

impl Prediction {
    /// Starts predicting from the server's mover after its move `applied`
    /// (0 when none yet): the next move is `applied + 1`.
    pub fn new(loco: Arc<Locomotion>, server: Mover, applied: u64) -> Result<Self, Error> {
        let character = Character::new(&loco)?;
        Ok(Self {
            loco,
            mover: server,
            character,
            next: applied + 1,
            log: VecDeque::with_capacity(LOG),
            offset: Vec3::ZERO,
        })
    }

    /// One tick: applies the player's move, animates, and returns the
    /// move's number (send it to the server with the move).
    pub fn step(&mut self, mv: PlayerInput, ground: &dyn Ground, up: UpField, dt: f32) -> u64 {
        let seq = self.next;
        self.next += 1;
        let mut input = moves::apply(&mut self.mover, ground, up, mv, dt);
        self.offset *= (-dt / SMOOTHING).exp();
        if self.offset.length_squared() < 1e-12 {
            self.offset = Vec3::ZERO;
        }
        input.position += self.offset;
        tick(&self.loco, &mut self.character, &input, ground);
        if self.log.len() == LOG {
            self.log.pop_front();
        }
        self.log.push_back(Logged {
            seq,
            mv,
            after: self.mover,
        });
        seq
    }

    /// Takes the server's word: its mover after its move `applied`.
    pub fn reconcile(
        &mut self,
        applied: u64,
        server: Mover,
        ground: &dyn Ground,
        up: UpField,
        dt: f32,
    ) -> Correction {
        let error = self
            .log
            .iter()
            .find(|l| l.seq == applied)
            .map(|l| l.after.position.distance(server.position));
        while self.log.front().is_some_and(|l| l.seq <= applied) {
            self.log.pop_front();
        }
        // A server ahead of every move sent (it cannot be, unless the
        // client restarted its numbering): continue after its number.
        if applied >= self.next {
            self.next = applied + 1;
        }
        let mut m = server;
        for l in &mut self.log {
            moves::apply(&mut m, ground, up, l.mv, dt);
            l.after = m;
        }
        let shift = m.position - self.mover.position;
        self.offset -= shift;
        if self.offset.length() > SNAP_LEGS * self.mover.leg {
            self.offset = Vec3::ZERO;
        }
        self.mover = m;
        Correction {
            seq: applied,
            error,
            shift: shift.length(),
            replayed: self.log.len(),
        }
    }

    /// The predicted mover now.
    pub fn mover(&self) -> &Mover {
        &self.mover
    }

    /// The animated character (drawn in place of the server's).
    pub fn character(&self) -> &Character {
        &self.character
    }

    pub fn locomotion(&self) -> &Arc<Locomotion> {
        &self.loco
    }

    /// The number the next move will get.
    pub fn next_seq(&self) -> u64 {
        self.next
    }

    /// Moves sent that the server has not confirmed yet.
    pub fn pending(&self) -> usize {
        self.log.len()
    }

    /// The correction still being faded out of the drawn root, world
    /// units.
    pub fn offset(&self) -> f32 {
        self.offset.length()
    }
}
