//! Who decides where a character goes: the player (inputs from a client),
//! a wanderer (random targets in a circle, with pauses) or a path follower
//! (waypoints in a loop). Each turns a character's situation into a
//! desired character-space velocity and turn rate for the [`Mover`].
//!
//! Wanderers draw their targets from their own seeded generator, so a
//! world replays exactly from the same start: the server and a browser
//! running the same world see the same walk.

use super::mover::Mover;
use super::moves::MoveQueue;
use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

/// The largest speed a player may ask for, in leg lengths per second
/// (a brisk run), and the fastest turn, rad/s.
pub const MAX_PLAYER_SPEED: f32 = 4.0;
pub const MAX_TURN: f32 = std::f32::consts::PI;

/// What drives one character.
#[derive(Clone, Debug, PartialEq)]
pub enum Controller {
    /// Inputs from the client holding the character's control token.
    Player(Player),
    /// Walks to random points within `radius` of `centre`, pausing now and
    /// then.
    Wander(Wander),
    /// Walks the waypoints in order, round and round.
    Path(Path),
}

/// A player: driven by a held input (set now and then, applied every
/// tick: simple clients and bots) until a client sends numbered moves
/// (one per tick, for a client that predicts its character; see
/// [`super::moves`]), which drive it from then on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Player {
    pub held: PlayerInput,
    pub moves: MoveQueue,
    /// The turn rate of the last move applied (the solver's input on a
    /// tick without a move).
    pub(crate) last_turn: f32,
}

impl Controller {
    /// A player standing still, waiting for input.
    pub fn player() -> Self {
        Controller::Player(Player::default())
    }
}

/// A player's input: what it wants now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlayerInput {
    /// Desired velocity, world space (m/s, or model units/s).
    pub velocity: Vec3,
    /// Turn rate about up, rad/s (positive = left).
    pub turn: f32,
}

impl PlayerInput {
    /// The input with its speed and turn clamped to what a character can
    /// do (`leg` is its leg length), and non-finite values replaced by
    /// zero: a client cannot make a character fly off or poison the
    /// solver with NaN.
    pub fn clamped(self, leg: f32) -> Self {
        let v = if self.velocity.is_finite() {
            self.velocity.clamp_length_max(MAX_PLAYER_SPEED * leg)
        } else {
            Vec3::ZERO
        };
        let t = if self.turn.is_finite() {
            self.turn.clamp(-MAX_TURN, MAX_TURN)
        } else {
            0.0
        };
        Self {
            velocity: v,
            turn: t,
        }
    }
}

/// Steering towards a point: walk at `speed`, turning towards the target
/// no faster than [`MAX_TURN`] / 2, slowing down for sharp turns.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Steering {
    /// Walking speed, world units per second.
    pub speed: f32,
    /// A target counts as reached within this distance.
    pub arrive: f32,
}

impl Steering {
    /// Desired (character-space velocity, turn rate) towards `target`.
    fn towards(&self, mover: &Mover, target: Vec3) -> (Vec3, f32) {
        let up = mover.orientation * Vec3::Y;
        let to = target - mover.position;
        let flat = to - up * to.dot(up);
        if flat.length() < 1e-6 {
            return (Vec3::ZERO, 0.0);
        }
        let forward = mover.orientation * Vec3::Z;
        let angle = forward.cross(flat).dot(up).atan2(forward.dot(flat));
        // Proportional turning, at most half the fastest turn: a gait, not
        // a pirouette.
        let turn = (angle * 2.0).clamp(-0.5 * MAX_TURN, 0.5 * MAX_TURN);
        // Slow down when facing away (no moonwalking to a target behind).
        let along = angle.cos().max(0.0);
        (Vec3::Z * self.speed * (0.25 + 0.75 * along), turn)
    }
}

/// The wanderer's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Wander {
    pub centre: Vec3,
    pub radius: f32,
    pub steering: Steering,
    rng: u64,
    target: Vec3,
    /// Seconds left standing still (0 while walking).
    pause: f32,
}

impl Wander {
    pub fn new(centre: Vec3, radius: f32, steering: Steering, seed: u64) -> Self {
        let mut w = Self {
            centre,
            radius: radius.max(0.0),
            steering,
            rng: splitmix(seed),
            target: centre,
            pause: 0.0,
        };
        w.target = w.pick();
        w
    }

    /// The point it is walking to.
    pub fn target(&self) -> Vec3 {
        self.target
    }

    fn next(&mut self) -> f32 {
        // xorshift64*, top 24 bits as a fraction in [0, 1).
        let mut x = self.rng;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.rng = x;
        (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A uniform point in the disc (x/z plane around the centre).
    fn pick(&mut self) -> Vec3 {
        let r = self.radius * self.next().sqrt();
        let a = self.next() * std::f32::consts::TAU;
        self.centre + Vec3::new(r * a.cos(), 0.0, r * a.sin())
    }

    fn desire(&mut self, mover: &Mover, dt: f32) -> (Vec3, f32) {
        if self.pause > 0.0 {
            self.pause -= dt;
            return (Vec3::ZERO, 0.0);
        }
        let to = self.target - mover.position;
        let up = mover.orientation * Vec3::Y;
        if (to - up * to.dot(up)).length() < self.steering.arrive {
            // One arrival in three pauses for 1–3 s: stop-and-go keeps the
            // parking and un-parking visible in the demo.
            if self.next() < 1.0 / 3.0 {
                self.pause = 1.0 + 2.0 * self.next();
            }
            self.target = self.pick();
        }
        self.steering.towards(mover, self.target)
    }
}

/// The path follower's state.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    pub waypoints: Vec<Vec3>,
    pub steering: Steering,
    next: usize,
}

impl Path {
    pub fn new(waypoints: Vec<Vec3>, steering: Steering) -> Self {
        Self {
            waypoints,
            steering,
            next: 0,
        }
    }

    /// The index of the waypoint it is walking to.
    pub fn next_waypoint(&self) -> usize {
        self.next
    }

    fn desire(&mut self, mover: &Mover) -> (Vec3, f32) {
        let Some(&target) = self.waypoints.get(self.next) else {
            return (Vec3::ZERO, 0.0);
        };
        let to = target - mover.position;
        let up = mover.orientation * Vec3::Y;
        if (to - up * to.dot(up)).length() < self.steering.arrive {
            self.next = (self.next + 1) % self.waypoints.len();
        }
        self.steering.towards(mover, self.waypoints[self.next])
    }
}

impl Controller {
    /// This tick's desired character-space velocity and turn rate.
    pub fn desire(&mut self, mover: &Mover, dt: f32) -> (Vec3, f32) {
        match self {
            Controller::Player(p) => (mover.orientation.inverse() * p.held.velocity, p.held.turn),
            Controller::Wander(w) => w.desire(mover, dt),
            Controller::Path(p) => p.desire(mover),
        }
    }

    /// The controller's kind as the API names it.
    pub fn kind(&self) -> &'static str {
        match self {
            Controller::Player(_) => "player",
            Controller::Wander(_) => "wander",
            Controller::Path(_) => "path",
        }
    }
}

/// SplitMix64: spreads any seed (0 included) over the generator's state.
fn splitmix(seed: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) | 1
}

/// A heading (about +Y) that faces from `from` towards `to`.
pub fn facing(from: Vec3, to: Vec3) -> Quat {
    let d = to - from;
    Quat::from_rotation_y(d.x.atan2(d.z))
}
