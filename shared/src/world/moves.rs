//! Numbered moves: how a client that predicts its own character drives it.
//!
//! A predicting client steps its own copy of the character's [`Mover`]
//! once per world tick with the player's input of that tick, and sends
//! each such *move* to the server, numbered from 1. The server applies
//! the same moves, in order, each exactly once, with the world's `dt`,
//! so after move `n` both movers are in the same state; it echoes the
//! number of the last move it applied with its mover, and the client
//! replays its younger moves from there ([`super::predict`]). What the
//! client predicted is then what the server computes, however long the
//! network takes — the classic client-side prediction of Quake and
//! Source, with the moves rather than the wall clock as the common time.
//!
//! The queue is the server's half. It decouples the two clocks: moves
//! arrive in bursts (TCP, a slow frame on the page), and each tick takes
//! one, or several to catch up when more than [`JITTER`] wait. Two
//! bounds keep a client honest and the server's memory flat:
//!
//! - *credit*: each tick earns one move, at most [`MAX_CREDIT`] saved, and
//!   each move spends one, so however fast a client sends, its character
//!   moves at most [`MAX_CREDIT`] ticks ahead of real time (a speed hack
//!   buys one second, once);
//! - *capacity*: at most [`MAX_QUEUED`] moves wait; more are refused.
//!
//! A client that stops sending (a closed tab) leaves the character walking
//! on the spot; after [`STARVED`] ticks without a move the server steps it
//! with "stand still" moves of its own, so it comes to rest. Those moves
//! are not the client's: when it comes back it sees the difference as one
//! correction.

use super::controller::PlayerInput;
use super::mover::{Mover, UpField};
use crate::solver::Input;
use crate::terrain::Ground;
use crate::Error;
use std::collections::VecDeque;

/// Moves waiting beyond which each tick applies several to catch up.
pub const JITTER: usize = 3;
/// Moves applied in one tick at most while catching up.
pub const CATCH_UP: usize = 4;
/// Ticks of movement a client may bank (one second at 60 Hz).
pub const MAX_CREDIT: u32 = 60;
/// Moves that may wait in the queue.
pub const MAX_QUEUED: usize = 120;
/// Moves one message may carry.
pub const MAX_PER_MESSAGE: usize = 16;
/// Ticks without a move after which the server stands the character
/// still by itself.
pub const STARVED: u32 = 60;

/// One move of a player's mover: the input clamped to what the character
/// can do, turned into its character space, stepped by `dt`. The server
/// and the predicting client both move with exactly this.
pub fn apply(
    mover: &mut Mover,
    ground: &dyn Ground,
    up: UpField,
    m: PlayerInput,
    dt: f32,
) -> Input {
    let m = m.clamped(mover.leg);
    let want = mover.orientation.inverse() * m.velocity;
    mover.step(ground, up, want, m.turn, dt)
}

/// The server's queue of one player's moves.
#[derive(Clone, Debug, PartialEq)]
pub struct MoveQueue {
    /// The number the next move must have.
    expected: u64,
    /// With their numbers.
    waiting: VecDeque<(u64, PlayerInput)>,
    /// The number of the last move applied (0: none yet).
    applied: u64,
    credit: u32,
    /// Ticks since a move was applied.
    idle: u32,
    /// A client has claimed the character (sent moves, maybe none).
    claimed: bool,
}

impl Default for MoveQueue {
    fn default() -> Self {
        Self {
            expected: 1,
            waiting: VecDeque::new(),
            applied: 0,
            credit: 0,
            idle: 0,
            claimed: false,
        }
    }
}

/// What one tick does with the queue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Due {
    /// Apply this many of the client's moves (taken with
    /// [`MoveQueue::pop`]); 0 leaves the mover where it is.
    Client(usize),
    /// The client has gone quiet: stand still by the server's own move.
    Starved,
}

impl MoveQueue {
    /// Queues `moves` numbered from `first`. Moves already received (a
    /// client resending after a reconnect) are skipped; a gap, too many at
    /// once or an overfull queue is refused with nothing queued. Returns
    /// how many were new. An empty list claims the character (its moves
    /// are echoed from then on) and says "my next move is `first`": a
    /// client back on a new socket after moves were lost on the old one
    /// resumes numbering there (the lost moves are simply not applied; the
    /// echo tells the client where the character is).
    pub fn push(&mut self, first: u64, moves: &[PlayerInput]) -> Result<usize, Error> {
        if moves.len() > MAX_PER_MESSAGE {
            return Err(Error::invalid(format!(
                "{} moves in one message, at most {MAX_PER_MESSAGE}",
                moves.len()
            )));
        }
        if first == 0 {
            return Err(Error::invalid("moves are numbered from 1"));
        }
        if moves.is_empty() {
            self.expected = self.expected.max(first);
            self.claimed = true;
            return Ok(0);
        }
        if first > self.expected {
            return Err(Error::invalid(format!(
                "moves from {first} but {} is the next expected: moves {}..{first} are missing",
                self.expected, self.expected
            )));
        }
        let skip = usize::try_from(self.expected - first).unwrap_or(usize::MAX);
        let new = moves.get(skip..).unwrap_or(&[]);
        if self.waiting.len() + new.len() > MAX_QUEUED {
            return Err(Error::invalid(format!(
                "{} moves are waiting already: at most {MAX_QUEUED} (the client runs ahead of the server)",
                self.waiting.len()
            )));
        }
        let start = self.expected;
        self.waiting
            .extend(new.iter().enumerate().map(|(i, m)| (start + i as u64, *m)));
        self.expected += new.len() as u64;
        self.claimed = true;
        Ok(new.len())
    }

    /// The number of the last move applied (0: none yet).
    pub fn applied(&self) -> u64 {
        self.applied
    }

    /// Moves received and not applied yet.
    pub fn waiting(&self) -> usize {
        self.waiting.len()
    }

    /// Whether a client has ever sent a move (or claimed the character):
    /// from then on moves, not the held input, drive it.
    pub fn in_use(&self) -> bool {
        self.claimed
    }

    /// This tick's share: earns a tick's credit and says how many moves to
    /// apply now.
    pub fn due(&mut self) -> Due {
        self.credit = (self.credit + 1).min(MAX_CREDIT);
        let want = match self.waiting.len() {
            0 => 0,
            n if n > JITTER => CATCH_UP.min(n - JITTER + 1),
            _ => 1,
        };
        let n = want.min(self.credit as usize);
        if n > 0 {
            self.idle = 0;
            Due::Client(n)
        } else {
            self.idle = self.idle.saturating_add(1);
            if self.idle > STARVED && self.waiting.is_empty() {
                Due::Starved
            } else {
                Due::Client(0)
            }
        }
    }

    /// The next move to apply (after [`MoveQueue::due`] said so).
    pub fn pop(&mut self) -> Option<PlayerInput> {
        let (seq, m) = self.waiting.pop_front()?;
        self.credit = self.credit.saturating_sub(1);
        self.applied = seq;
        Some(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn mv(z: f32) -> PlayerInput {
        PlayerInput {
            velocity: Vec3::new(0.0, 0.0, z),
            turn: 0.0,
        }
    }

    fn run(q: &mut MoveQueue) -> usize {
        match q.due() {
            Due::Client(n) => {
                for _ in 0..n {
                    q.pop().unwrap();
                }
                n
            }
            Due::Starved => 0,
        }
    }

    #[test]
    fn moves_are_applied_once_in_order_and_resends_are_skipped() {
        let mut q = MoveQueue::default();
        assert!(!q.in_use());
        assert_eq!(q.push(1, &[]).unwrap(), 0);
        assert!(q.in_use(), "an empty list claims it");
        assert_eq!(q.push(1, &[mv(1.0), mv(2.0)]).unwrap(), 2);
        // 2 and 3: 2 is a resend.
        assert_eq!(q.push(2, &[mv(2.0), mv(3.0)]).unwrap(), 1);
        assert!(q.push(5, &[mv(5.0)]).is_err(), "4 is missing");
        // A claim resumes the numbering where the client is (moves 4..9
        // were lost with an old socket); an older claim changes nothing.
        assert_eq!(q.push(10, &[]).unwrap(), 0);
        assert_eq!(q.push(2, &[]).unwrap(), 0);
        assert_eq!(q.push(10, &[mv(10.0)]).unwrap(), 1);
        assert!(q.push(0, &[mv(0.0)]).is_err());
        assert!(q.push(4, &[mv(0.0); MAX_PER_MESSAGE + 1]).is_err());
        assert_eq!(q.due(), Due::Client(1));
        assert_eq!(q.pop(), Some(mv(1.0)));
        assert_eq!(q.applied(), 1);
        run(&mut q);
        run(&mut q);
        assert_eq!(q.applied(), 3);
        assert_eq!(q.due(), Due::Client(1));
        assert_eq!(q.pop(), Some(mv(10.0)));
        assert_eq!(q.due(), Due::Client(0));
    }

    #[test]
    fn a_burst_is_caught_up_but_credit_bounds_a_fast_client() {
        let mut q = MoveQueue::default();
        // Ten ticks of nothing bank ten ticks' credit.
        for _ in 0..10 {
            run(&mut q);
        }
        let mut seq = 1;
        for _ in 0..7 {
            q.push(seq, &[mv(1.0); 16]).unwrap();
            seq += 16;
        }
        assert!(
            q.push(seq, &[mv(1.0); 16]).is_err(),
            "more than the queue holds"
        );
        let mut applied = Vec::new();
        for _ in 0..40 {
            applied.push(run(&mut q));
        }
        assert_eq!(applied[0], CATCH_UP, "catches up");
        // 50 ticks in all: at most 50 moves, however many were sent.
        assert!(q.applied() <= 50, "{}", q.applied());
        // Once the bank is spent, one move per tick.
        assert!(applied[20..].iter().all(|&n| n == 1), "{applied:?}");
    }

    /// A hostile or confused client: resends, gaps, bursts, oversized
    /// messages, in random order against random ticks. Whatever it does,
    /// the server applies a prefix of the client's moves, in order, each
    /// once, never more than real time plus the bank, and never holds more
    /// than the queue's capacity.
    #[test]
    fn whatever_a_client_sends_moves_apply_once_in_order_within_credit() {
        let mut rng = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move |n: u64| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            rng % n.max(1)
        };
        let client: Vec<PlayerInput> = (0..5000).map(|i| mv(i as f32)).collect();
        let mut q = MoveQueue::default();
        let mut applied = Vec::new();
        for tick in 1..=3000u64 {
            for _ in 0..next(3) {
                let expected = q.expected;
                let first = (expected as i64 + next(40) as i64 - 30).max(0) as u64;
                // Non-empty: an empty list is a claim, which may resume
                // the numbering further on (its own test above).
                let len = 1 + next(MAX_PER_MESSAGE as u64 + 3) as usize;
                let from = (first.max(1) - 1) as usize;
                let moves = &client[from.min(client.len())..(from + len).min(client.len())];
                let r = q.push(first, moves);
                let fits = q.waiting() <= MAX_QUEUED;
                assert!(fits);
                if first == 0 || first > expected || moves.len() > MAX_PER_MESSAGE {
                    assert!(
                        r.is_err(),
                        "first {first}, expected {expected}, {} moves",
                        moves.len()
                    );
                }
            }
            if let Due::Client(n) = q.due() {
                for _ in 0..n {
                    applied.push(q.pop().expect("due moves are waiting"));
                }
            }
            assert!(
                applied.len() as u64 <= tick + u64::from(MAX_CREDIT),
                "{} moves in {tick} ticks",
                applied.len()
            );
            assert_eq!(q.applied(), applied.len() as u64);
        }
        assert!(applied.len() > 1000, "{}", applied.len());
        assert_eq!(&client[..applied.len()], &applied[..]);
    }

    #[test]
    fn a_quiet_client_starves_after_a_second() {
        let mut q = MoveQueue::default();
        q.push(1, &[mv(1.0)]).unwrap();
        run(&mut q);
        for _ in 0..STARVED {
            assert_eq!(q.due(), Due::Client(0));
        }
        assert_eq!(q.due(), Due::Starved);
        q.push(2, &[mv(1.0)]).unwrap();
        assert_eq!(q.due(), Due::Client(1));
    }
}
