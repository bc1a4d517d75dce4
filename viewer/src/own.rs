//! The visitor's own character: predicted here, not waited for.
//!
//! Every world tick the keys become one move: the library's
//! [`Prediction`] applies it to the local mover and animates the
//! character at once (so it responds on the next frame, whatever the
//! latency), and the move is queued for the server, numbered. The
//! server's `moved` echoes are reconciled as they come; the size of each
//! correction is kept for the network panel and the tests. The character
//! is drawn from the prediction, not from the (delayed, interpolated)
//! stream.

use crate::controls::Keys;
use crate::stream::Echo;
use footfall::{
    eval::Scale,
    solver::Locomotion,
    terrain::Ground,
    wire::{CharacterFrame, ClientMessage},
    world::{moves::MAX_PER_MESSAGE, Prediction, UpField},
};
use glam::Vec3;
use std::sync::Arc;

/// Ticks one frame may step at most: after a longer stall (a hidden tab)
/// the page does not replay the lost time; the server stands the
/// character still meanwhile and the next echo corrects it.
pub const MAX_STEPS: u32 = 30;

/// Figures of the prediction, for the network panel and tests.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OwnStats {
    /// Echoes reconciled.
    pub corrections: u64,
    /// How far the current predicted position moved at the last and the
    /// largest reconciliation (metres, or model units).
    pub last_shift: f32,
    pub max_shift: f32,
    /// How far the prediction after the server's last move was from the
    /// server's, at the last and the largest reconciliation.
    pub last_error: f32,
    pub max_error: f32,
    /// Moves sent and not yet confirmed.
    pub pending: usize,
    /// Frames from a key press to the character moving on screen (1: the
    /// next frame), the last and the largest.
    pub last_response: Option<u32>,
    pub max_response: u32,
    pub moves_sent: u64,
}

pub struct Own {
    pub id: u32,
    token: String,
    loco: Arc<Locomotion>,
    /// W's speed: the model's walk.
    speed: f32,
    prediction: Option<Prediction>,
    /// Seconds not yet stepped (down to minus one tick after a tick
    /// stepped early for a key press).
    pending_time: f64,
    last_keys: Keys,
    /// A key press waiting to show: the frame it was seen in and the drawn
    /// root then.
    press: Option<(u64, Vec3)>,
    pub stats: OwnStats,
}

impl Own {
    /// The character `id` (of model `loco`) the server spawned for us.
    pub fn new(id: u32, token: String, loco: Arc<Locomotion>) -> Self {
        let speed = Scale::of(&loco).map_or(loco.leg_length, |s| s.walk_speed());
        Self {
            id,
            token,
            loco,
            speed,
            prediction: None,
            pending_time: 0.0,
            last_keys: Keys::default(),
            press: None,
            stats: OwnStats::default(),
        }
    }

    /// The message that claims the character on a (new) socket, so the
    /// server echoes its mover: the moves from the next number on, none.
    pub fn claim(&self) -> ClientMessage {
        ClientMessage::Moves {
            character: self.id,
            token: self.token.clone(),
            seq: self.prediction.as_ref().map_or(1, |p| p.next_seq()),
            moves: Vec::new(),
        }
    }

    /// Whether the prediction has started (the first echo came).
    pub fn predicting(&self) -> bool {
        self.prediction.is_some()
    }

    /// The server's word on our character: starts the prediction, or
    /// reconciles it.
    pub fn echo(&mut self, e: &Echo, ground: &dyn Ground, up: UpField, dt: f32) {
        if e.character != self.id {
            return;
        }
        let server = e.mover(self.loco.leg_length);
        match &mut self.prediction {
            None => self.prediction = Prediction::new(self.loco.clone(), server, e.seq).ok(),
            Some(p) => {
                let c = p.reconcile(e.seq, server, ground, up, dt);
                let s = &mut self.stats;
                s.corrections += 1;
                s.last_shift = c.shift;
                s.max_shift = s.max_shift.max(c.shift);
                if let Some(err) = c.error {
                    s.last_error = err;
                    s.max_error = s.max_error.max(err);
                }
                s.pending = p.pending();
            }
        }
    }

    /// One page frame (`frame` counts them, `dt` seconds since the last):
    /// the world ticks due now, each one move from `keys`; returns the
    /// messages that send them.
    pub fn frame(
        &mut self,
        frame: u64,
        dt: f64,
        keys: Keys,
        ground: &dyn Ground,
        up: UpField,
        tick_dt: f32,
    ) -> Vec<ClientMessage> {
        let mut out = Vec::new();
        let Some(p) = &mut self.prediction else {
            return out;
        };
        let changed = keys != self.last_keys;
        let pressed = changed && keys != Keys::default();
        self.last_keys = keys;
        if pressed {
            self.press = Some((frame, p.character().root_position));
        }
        self.pending_time += dt;
        let mut steps = (self.pending_time / f64::from(tick_dt)).floor() as u32;
        if steps > MAX_STEPS {
            steps = MAX_STEPS;
            self.pending_time = 0.0;
        } else {
            if changed && steps == 0 {
                // A key pressed (or let go) in a frame shorter than the
                // time left to the next tick: that tick is stepped now
                // rather than a frame later, so the change shows on this
                // frame whatever the frame rate's jitter; the next frame
                // steps one tick fewer (the time owed is at most a tick).
                steps = 1;
            }
            self.pending_time -= f64::from(steps) * f64::from(tick_dt);
        }
        let mut batch: Vec<[f32; 4]> = Vec::new();
        let mut first = p.next_seq();
        for _ in 0..steps {
            let input = keys.input(p.mover().orientation, self.speed);
            let seq = p.step(input, ground, up, tick_dt);
            if batch.is_empty() {
                first = seq;
            }
            let v = input.velocity;
            batch.push([v.x, v.y, v.z, input.turn]);
            if batch.len() == MAX_PER_MESSAGE {
                out.push(message(
                    self.id,
                    &self.token,
                    &mut self.stats,
                    first,
                    std::mem::take(&mut batch),
                ));
            }
        }
        if !batch.is_empty() {
            out.push(message(self.id, &self.token, &mut self.stats, first, batch));
        }
        let p = self.prediction.as_ref().expect("predicting");
        self.stats.pending = p.pending();
        if let Some((at, root)) = self.press {
            if p.character().root_position.distance(root) > 1e-4 * self.loco.leg_length {
                let n = (frame - at + 1) as u32;
                self.stats.last_response = Some(n);
                self.stats.max_response = self.stats.max_response.max(n);
                self.press = None;
            }
        }
        out
    }

    /// The predicted state, to draw in place of the streamed one; false
    /// before the prediction has started.
    pub fn state_into(&self, out: &mut CharacterFrame) -> bool {
        match &self.prediction {
            Some(p) => {
                out.capture_into(p.character());
                true
            }
            None => false,
        }
    }

    /// Where the predicted character stands.
    pub fn position(&self) -> Option<Vec3> {
        self.prediction
            .as_ref()
            .map(|p| p.character().root_position)
    }
}

/// A `moves` message, counted.
fn message(
    id: u32,
    token: &str,
    stats: &mut OwnStats,
    seq: u64,
    moves: Vec<[f32; 4]>,
) -> ClientMessage {
    stats.moves_sent += moves.len() as u64;
    ClientMessage::Moves {
        character: id,
        token: token.to_owned(),
        seq,
        moves,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use footfall::world::{demo, Controller};
    use glam::Quat;

    /// The page against a world, with `latency` frames each way: W held
    /// from frame 20, released at 120.
    #[test]
    fn w_moves_the_character_on_the_next_frame_and_echoes_barely_correct_it() {
        let (own, moved, _) = drive(|_, tick| tick);
        let s = own.stats;
        assert_eq!(s.last_response, Some(1), "{s:?}");
        assert!(s.corrections > 50, "{s:?}");
        assert!(s.max_shift < 1e-4 && s.max_error < 1e-4, "{s:?}");
        assert!(s.moves_sent > 200, "{s:?}");
        assert!(moved > 1.0, "{moved}");
    }

    /// Page frames that alternate half a tick and a tick and a half (the
    /// jitter of a loaded browser): W is pressed in a short frame, one
    /// that no tick falls in, and still shows on it; let go in another,
    /// the move that stops it is stepped and sent in that frame too.
    #[test]
    fn w_pressed_in_a_frame_shorter_than_a_tick_shows_on_that_frame() {
        let (own, moved, released) = drive(|frame, tick| {
            if frame % 2 == 0 {
                0.5 * tick
            } else {
                1.5 * tick + 1e-9
            }
        });
        let s = own.stats;
        assert_eq!(s.max_response, 1, "{s:?}");
        assert!(s.corrections > 50, "{s:?}");
        // Ticks stepped early are owed, not added: the page stepped no
        // more moves than its time holds (240 frames of a tick on
        // average, the first echo some frames in), and the server agreed.
        assert!(s.moves_sent > 200 && s.moves_sent <= 240, "{s:?}");
        assert!(s.max_shift < 1e-4 && s.max_error < 1e-4, "{s:?}");
        assert!(moved > 1.0, "{moved}");
        assert_eq!(
            released,
            Some(true),
            "the release frame sent no standing move"
        );
    }

    /// Runs 240 page frames (`frame_dt(frame, tick)` seconds each) against
    /// a world stepping a tick a frame, with 6 frames of latency each way;
    /// returns the page's character, how far the server's moved, and
    /// whether the frame W was let go in (120) sent a move standing still
    /// (`None`: it sent nothing).
    fn drive(frame_dt: impl Fn(u64, f64) -> f64) -> (Own, f32, Option<bool>) {
        let mut released = None;
        let (mut w, slots) = demo::world(1).unwrap();
        let biped = slots.iter().find(|s| s.0 == "biped").unwrap().1;
        let loco = w.models()[biped].clone();
        let id = w
            .spawn(
                biped,
                Vec3::new(-1.5, 0.0, 1.5),
                Quat::IDENTITY,
                Controller::player(),
            )
            .unwrap();
        let (ground, up) = w.terrain().build().unwrap();
        let dt = 1.0 / 60.0;
        let mut own = Own::new(id, "t".into(), loco);
        let latency = 6;
        let mut up_queue: Vec<(u64, ClientMessage)> = vec![(latency, own.claim())];
        let mut down: Vec<(u64, Echo)> = Vec::new();
        let mut last = None;
        for frame in 0..240u64 {
            // The page: echoes due, then keys.
            down.retain(|(at, e)| {
                if *at <= frame {
                    own.echo(e, ground.as_ref(), up, dt);
                    false
                } else {
                    true
                }
            });
            let keys = Keys {
                forward: (20..120).contains(&frame),
                ..Keys::default()
            };
            let page_dt = frame_dt(frame, f64::from(dt));
            let out = own.frame(frame, page_dt, keys, ground.as_ref(), up, dt);
            if frame == 120 {
                released = out.iter().find_map(|m| match m {
                    ClientMessage::Moves { moves, .. } => moves.first().map(|v| v[..3] == [0.0; 3]),
                    _ => None,
                });
            }
            up_queue.extend(out.into_iter().map(|m| (frame + latency, m)));
            // The server.
            up_queue.retain(|(at, m)| {
                if *at > frame {
                    return true;
                }
                if let ClientMessage::Moves { seq, moves, .. } = m {
                    let mv: Vec<_> = moves
                        .iter()
                        .map(|m| footfall::world::PlayerInput {
                            velocity: Vec3::new(m[0], m[1], m[2]),
                            turn: m[3],
                        })
                        .collect();
                    w.queue_moves(id, *seq, &mv).unwrap();
                }
                false
            });
            w.step(dt);
            let a = w.agent(id).unwrap();
            let Controller::Player(p) = &a.controller else {
                panic!()
            };
            let echo = (p.moves.applied(), a.mover);
            if last != Some(echo) {
                last = Some(echo);
                down.push((
                    frame + latency,
                    Echo {
                        character: id,
                        tick: w.tick(),
                        seq: echo.0,
                        position: echo.1.position,
                        orientation: echo.1.orientation,
                        velocity: echo.1.local_velocity,
                    },
                ));
            }
        }
        assert!(own.predicting());
        let mut f = CharacterFrame::default();
        assert!(own.state_into(&mut f));
        let server = w.agent(id).unwrap().mover.position;
        (own, server.distance(Vec3::new(-1.5, 0.0, 1.5)), released)
    }
}
