//! `GET /api/v1/worlds/{id}/stream`: the WebSocket a client watches a
//! world through (docs/PROTOCOL.md).
//!
//! One task per client. It forwards each tick's snapshot as a binary
//! frame holding the characters inside the client's interest sphere,
//! encoded against the newest tick the client acknowledged that is still
//! in the world's history (a keyframe for characters it did not have
//! then), and it answers the client's JSON messages: subscribe, input for
//! a character it holds the token of, acknowledgements.
//!
//! Backpressure: snapshots reach the task through a bounded broadcast
//! queue; while the socket is slow to take a frame the queue fills and
//! the oldest frames are dropped and counted — memory per client is
//! bounded whatever the client does. Bad messages get an error message
//! back; [`MAX_ERRORS`] of them close the socket with code 1008.

use super::{error::ApiError, worlds::find, AppState};
use crate::sim::{self, Command, HostedWorld, Metrics, Snapshot};
use axum::{
    extract::{
        ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade},
        Path, State,
    },
    response::Response,
};
use footfall::{
    wire::{self, ClientMessage, FrameWriter, Header, ServerMessage},
    world::{Mover, PlayerInput},
};
use glam::Vec3;
use std::collections::VecDeque;
use std::sync::Arc;
use tokio::sync::{broadcast::error::RecvError, mpsc};

/// Bad messages tolerated before the socket is closed (each good message
/// forgives one).
pub const MAX_ERRORS: u32 = 16;
/// Close code for a client that kept sending bad messages (RFC 6455:
/// policy violation).
pub const CLOSE_POLICY: u16 = 1008;
/// Hard cap on one incoming WebSocket message; larger ones end the
/// connection at the protocol level (the soft cap for an error reply is
/// `wire::MAX_CLIENT_MESSAGE`).
const MAX_INCOMING: usize = 64 * 1024;
/// The socket's read buffer. tungstenite zero-fills its whole read buffer
/// on every read (128 KiB by default): with 50 clients acknowledging 60
/// frames a second that memset was 7 % of the server's CPU in the load
/// test. Client messages are at most 4 KiB; a longer one is read in
/// several chunks.
const READ_BUFFER: usize = 8 * 1024;

pub async fn stream(
    State(state): State<AppState>,
    Path(id): Path<u32>,
    ws: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let world = find(&state, id)?;
    let ws = ws.map_err(|r| {
        ApiError::new(
            axum::http::StatusCode::BAD_REQUEST,
            "not_a_websocket",
            format!("this is a WebSocket endpoint: {}", r.body_text()),
        )
    })?;
    let metrics = state.metrics.clone();
    Ok(ws
        .max_message_size(MAX_INCOMING)
        .max_frame_size(MAX_INCOMING)
        .read_buffer_size(READ_BUFFER)
        .on_upgrade(move |socket| async move {
            metrics.connections.inc();
            Session::new(world, metrics.clone()).run(socket).await;
            metrics.connections.dec();
        }))
}

/// What the client sees of the world.
#[derive(Clone, Copy)]
struct Interest {
    centre: Vec3,
    radius: f32,
}

impl Interest {
    fn contains(&self, p: Vec3) -> bool {
        p.distance_squared(self.centre) <= self.radius * self.radius
    }
}

/// What a message did.
enum Outcome {
    Fine,
    Bad(&'static str, String),
}

struct Session {
    world: Arc<HostedWorld>,
    metrics: Metrics,
    /// `None`: everything.
    interest: Option<Interest>,
    /// The newest tick the client acknowledged.
    acked: Option<u64>,
    /// The ticks sent (oldest first) with the ids each held, sorted: a
    /// delta may only refer to a character the client had at its baseline.
    sent: VecDeque<(u64, Vec<u32>)>,
    /// The welcome went out, and the model slots announced so far.
    welcomed: bool,
    models_sent: usize,
    errors: u32,
    writer: FrameWriter,
    /// Characters this socket drives by moves, with the echo last sent.
    driving: Vec<(u32, Option<(u64, Mover)>)>,
    /// Refusals of moves, from the tick thread.
    refusals: (mpsc::Sender<String>, mpsc::Receiver<String>),
}

/// Characters one socket may drive by moves at once.
pub const MAX_DRIVEN: usize = 8;

impl Session {
    fn new(world: Arc<HostedWorld>, metrics: Metrics) -> Self {
        Self {
            world,
            metrics,
            interest: None,
            acked: None,
            sent: VecDeque::with_capacity(sim::HISTORY),
            welcomed: false,
            models_sent: 0,
            errors: 0,
            writer: FrameWriter::new(),
            driving: Vec::new(),
            refusals: mpsc::channel(4),
        }
    }

    async fn run(mut self, mut socket: WebSocket) {
        let mut frames = self.world.frames.subscribe();
        if !self.announce(&mut socket).await {
            return;
        }
        loop {
            tokio::select! {
                r = frames.recv() => match r {
                    Ok(snapshot) => {
                        if !self.announce(&mut socket).await
                            || !self.echo(&mut socket, &snapshot).await
                            || !self.send_frame(&mut socket, &snapshot).await
                        {
                            return;
                        }
                    }
                    Err(RecvError::Lagged(n)) => {
                        self.metrics.frames_dropped.inc_by(n);
                    }
                    Err(RecvError::Closed) => return,
                },
                Some(why) = self.refusals.1.recv() => {
                    if !self.refuse(&mut socket, "moves_refused", why).await {
                        return;
                    }
                }
                m = socket.recv() => {
                    let Some(Ok(msg)) = m else { return };
                    let outcome = match msg {
                        Message::Text(t) => self.handle(t.as_str()),
                        Message::Binary(_) => Outcome::Bad(
                            "unexpected_binary",
                            "client messages are JSON text (docs/PROTOCOL.md)".into(),
                        ),
                        Message::Close(_) => return,
                        Message::Ping(_) | Message::Pong(_) => Outcome::Fine,
                    };
                    match outcome {
                        Outcome::Fine => self.errors = self.errors.saturating_sub(1),
                        Outcome::Bad(code, message) => {
                            if !self.refuse(&mut socket, code, message).await {
                                return;
                            }
                        }
                    }
                }
            }
        }
    }

    /// Tells the client what was refused and why; false once the socket
    /// is closed (gone, or [`MAX_ERRORS`] refusals).
    async fn refuse(&mut self, socket: &mut WebSocket, code: &str, message: String) -> bool {
        self.metrics.client_errors.inc();
        self.errors += 1;
        let reply = ServerMessage::Error {
            code: code.into(),
            message,
        };
        if !send_json(socket, &reply).await {
            return false;
        }
        if self.errors >= MAX_ERRORS {
            let _ = socket
                .send(Message::Close(Some(CloseFrame {
                    code: CLOSE_POLICY,
                    reason: "too many bad messages".into(),
                })))
                .await;
            return false;
        }
        true
    }

    /// The server's mover of each character this socket drives, when it
    /// changed: sent before the frame of the same tick.
    async fn echo(&mut self, socket: &mut WebSocket, snap: &Snapshot) -> bool {
        for k in 0..self.driving.len() {
            let (id, last) = self.driving[k];
            let Some(echo) = snap.entry(id).and_then(|e| e.echo) else {
                continue;
            };
            if last == Some(echo) {
                continue;
            }
            self.driving[k].1 = Some(echo);
            let (seq, m) = echo;
            let msg = ServerMessage::Moved {
                character: id,
                tick: snap.tick,
                seq,
                position: m.position.to_array(),
                orientation: m.orientation.to_array(),
                velocity: m.local_velocity.to_array(),
            };
            if !send_json(socket, &msg).await {
                return false;
            }
        }
        true
    }

    /// Whether `token` is the control token of player `character`.
    fn authorise(&self, character: u32, token: &str) -> Result<(), Outcome> {
        let owner = self
            .world
            .owners
            .lock()
            .ok()
            .and_then(|o| o.get(&character).cloned());
        let Some(owner) = owner.filter(|o| sim::same_token(token, &o.token)) else {
            return Err(Outcome::Bad(
                "unauthorized",
                format!("that is not the control token of character {character}"),
            ));
        };
        if owner.controller != "player" {
            return Err(Outcome::Bad(
                "not_a_player",
                format!(
                    "character {character} has a '{}' controller",
                    owner.controller
                ),
            ));
        }
        Ok(())
    }

    /// Sends the welcome (first call) or the model slots added since.
    async fn announce(&mut self, socket: &mut WebSocket) -> bool {
        let slots = self.world.layouts();
        if self.welcomed && slots.len() == self.models_sent {
            return true;
        }
        let models = slots
            .iter()
            .enumerate()
            .map(|(i, s)| wire::ModelInfo {
                model: i as u32,
                name: s.id.clone(),
                layout: s.layout.info(),
            })
            .collect();
        let msg = if !self.welcomed {
            ServerMessage::Welcome {
                version: wire::VERSION,
                world: self.world.id,
                tick: self.world.latest().map_or(0, |s| s.tick),
                tick_hz: self.world.tick_hz,
                terrain: self.world.terrain.clone(),
                models,
            }
        } else {
            ServerMessage::Models { models }
        };
        self.welcomed = true;
        self.models_sent = slots.len();
        send_json(socket, &msg).await
    }

    async fn send_frame(&mut self, socket: &mut WebSocket, snap: &Snapshot) -> bool {
        let slots = self.world.layouts();
        // The baseline: the acknowledged tick, if still in the history,
        // with the ids this client had then.
        let base = self.acked.and_then(|t| {
            let s = self.world.snapshot_at(t)?;
            let i = self.sent.iter().position(|(k, _)| *k == t)?;
            Some((s, i))
        });
        let keys = snap.encodings(None);
        let deltas = base.as_ref().map(|(b, _)| snap.encodings(Some(b)));
        self.writer.begin(&Header {
            world: self.world.id,
            tick: snap.tick,
            server_time_us: snap.time_us,
            baseline: base.as_ref().map(|(b, _)| b.tick),
        });
        let held: &[u32] = base.as_ref().map_or(&[], |(_, i)| &self.sent[*i].1);
        let mut ids = Vec::with_capacity(held.len() + 16);
        for (i, e) in snap.entries.iter().enumerate() {
            if self.interest.is_some_and(|r| !r.contains(e.position)) {
                continue;
            }
            if ids.len() >= wire::MAX_CHARACTERS {
                break;
            }
            let delta = deltas
                .as_ref()
                .filter(|_| held.binary_search(&e.id).is_ok())
                .and_then(|d| d.get(snap, i, &slots))
                .filter(|d| d.delta);
            let Some(entry) = delta.or_else(|| keys.get(snap, i, &slots)) else {
                continue;
            };
            if self.writer.raw_entry(&entry.bytes).is_err() {
                break;
            }
            ids.push(e.id);
        }
        // Characters the client had in its last frame and no longer sees.
        if let Some((_, last)) = self.sent.back() {
            for id in last {
                if ids.binary_search(id).is_err() && self.writer.removed(*id).is_err() {
                    break;
                }
            }
        }
        let bytes = self.writer.finish().to_vec();
        if self.sent.len() == sim::HISTORY {
            self.sent.pop_front();
        }
        self.sent.push_back((snap.tick, ids));
        let n = bytes.len() as u64;
        if socket.send(Message::Binary(bytes.into())).await.is_err() {
            return false;
        }
        self.metrics.frames_sent.inc();
        self.metrics.bytes_sent.inc_by(n);
        true
    }

    fn handle(&mut self, text: &str) -> Outcome {
        if text.len() > wire::MAX_CLIENT_MESSAGE {
            return Outcome::Bad(
                "too_large",
                format!(
                    "a client message may be at most {} bytes, this one is {}",
                    wire::MAX_CLIENT_MESSAGE,
                    text.len()
                ),
            );
        }
        let msg = match ClientMessage::parse(text) {
            Ok(m) => m,
            Err(e) => return Outcome::Bad("malformed", e.to_string()),
        };
        match msg {
            ClientMessage::Subscribe { centre, radius } => {
                let centre = Vec3::from(centre);
                if !(centre.is_finite() && radius.is_finite() && radius > 0.0) {
                    return Outcome::Bad(
                        "bad_subscribe",
                        "the interest centre must be finite and the radius positive".into(),
                    );
                }
                self.interest = Some(Interest { centre, radius });
                Outcome::Fine
            }
            ClientMessage::Input {
                character,
                token,
                velocity,
                turn,
            } => {
                if let Err(bad) = self.authorise(character, &token) {
                    return bad;
                }
                let input = PlayerInput {
                    velocity: Vec3::from(velocity),
                    turn,
                };
                self.world.send(Command::Input {
                    id: character,
                    input,
                });
                Outcome::Fine
            }
            ClientMessage::Moves {
                character,
                token,
                seq,
                moves,
            } => {
                if let Err(bad) = self.authorise(character, &token) {
                    return bad;
                }
                if !self.driving.iter().any(|d| d.0 == character) {
                    if self.driving.len() >= MAX_DRIVEN {
                        return Outcome::Bad(
                            "too_many_driven",
                            format!("one socket drives at most {MAX_DRIVEN} characters by moves"),
                        );
                    }
                    self.driving.push((character, None));
                }
                let moves = moves
                    .iter()
                    .map(|m| PlayerInput {
                        velocity: Vec3::new(m[0], m[1], m[2]),
                        turn: m[3],
                    })
                    .collect();
                self.world.send(Command::Moves {
                    id: character,
                    first: seq,
                    moves,
                    refused: self.refusals.0.clone(),
                });
                Outcome::Fine
            }
            ClientMessage::Ack { tick } => {
                let newest = self.sent.back().map_or(0, |s| s.0);
                if tick > newest {
                    return Outcome::Bad(
                        "bad_ack",
                        format!("tick {tick} has not been sent yet (newest {newest})"),
                    );
                }
                // An acknowledgement older than the history is harmless:
                // the next frames are keyframes until a newer one comes.
                if self.acked.is_none_or(|a| tick > a) {
                    self.acked = Some(tick);
                }
                Outcome::Fine
            }
        }
    }
}

async fn send_json(socket: &mut WebSocket, msg: &ServerMessage) -> bool {
    let text = msg.to_json();
    socket.send(Message::Text(text.into())).await.is_ok()
}
