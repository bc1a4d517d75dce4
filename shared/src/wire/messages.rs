//! The JSON control messages sent as text over the same socket as the
//! binary frames, tagged by `"type"`. Parsing refuses unknown types and
//! fields, non-finite numbers and oversized text with an [`Error::Wire`]
//! whose offset points into the message (at a syntax error; 0 for a
//! wrong field, where serde_json keeps no position).

use super::layout::LayoutInfo;
use crate::Error;
use serde::{Deserialize, Serialize};

/// The largest client message a server accepts, bytes. Every client
/// message is small (an input with a short token is ~150 bytes); the cap
/// bounds what a client can make the server parse.
pub const MAX_CLIENT_MESSAGE: usize = 4096;

/// The largest server message a client accepts, bytes (a welcome lists
/// every model of the world).
pub const MAX_SERVER_MESSAGE: usize = 1 << 20;

/// Client → server.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ClientMessage {
    /// Stream the characters within `radius` of `centre` (world units).
    Subscribe { centre: [f32; 3], radius: f32 },
    /// Steer `character` (the token proves the client may): `velocity` is
    /// the desired world velocity, `turn` the turning rate about up in
    /// rad/s (positive = left); the server's controller may also turn the
    /// character to face its velocity.
    Input {
        character: u32,
        token: String,
        velocity: [f32; 3],
        turn: f32,
    },
    /// The newest frame the client decoded: the server codes the next
    /// frames as deltas against it.
    Ack { tick: u64 },
    /// Numbered moves of a client predicting `character` (one per world
    /// tick, `world::moves`): `seq` is the first one's number (from 1),
    /// each move `[vx, vy, vz, turn]` (world velocity, turn rate about
    /// up), at most `world::moves::MAX_PER_MESSAGE`. Moves already
    /// received are skipped, so resending after a reconnect is safe. An
    /// empty list claims the character: the socket is sent `moved` for it
    /// from then on.
    Moves {
        character: u32,
        token: String,
        seq: u64,
        moves: Vec<[f32; 4]>,
    },
}

/// One model of the world as the welcome lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelInfo {
    /// The id frames use for it.
    pub model: u32,
    pub name: String,
    /// The server's layout: the client builds its own with
    /// `Layout::new` and checks it against this (`Layout::check`).
    pub layout: LayoutInfo,
}

/// Server → client.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ServerMessage {
    /// First message on a socket.
    Welcome {
        /// The binary frames' version (`wire::VERSION`).
        version: u8,
        world: u32,
        /// The server's current tick and its rate.
        tick: u64,
        tick_hz: f32,
        /// The world's ground: build it with `TerrainSpec::build` to
        /// predict on exactly the server's terrain.
        terrain: crate::world::TerrainSpec,
        models: Vec<ModelInfo>,
    },
    /// Models added to the world since the welcome (sent before the first
    /// frame that uses them): the whole list, welcome's included.
    Models { models: Vec<ModelInfo> },
    /// The server's mover of a character this socket drives by moves,
    /// after its move `seq` (0: none yet), as of `tick`: the client
    /// reconciles its prediction with it (`world::Prediction`). Sent
    /// before the frame of that tick, whenever it changed. Exact floats
    /// (JSON round-trips f32).
    Moved {
        character: u32,
        tick: u64,
        seq: u64,
        position: [f32; 3],
        orientation: [f32; 4],
        /// Character space.
        velocity: [f32; 3],
    },
    /// Something the client sent was refused; `code` is stable and
    /// machine-readable (e.g. `bad_message`, `forbidden`), `message` is
    /// for people.
    Error { code: String, message: String },
}

/// Byte offset of serde_json's 1-based line and column in `text`.
fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    (start + column.saturating_sub(1)).min(text.len())
}

fn parse<T: for<'de> Deserialize<'de>>(text: &str, cap: usize, what: &str) -> Result<T, Error> {
    if text.len() > cap {
        return Err(Error::Wire {
            at: cap,
            reason: format!("{what} of {} bytes, at most {cap} accepted", text.len()),
        });
    }
    serde_json::from_str(text).map_err(|e| Error::Wire {
        at: offset_of(text, e.line(), e.column()),
        reason: format!("{what}: {e}"),
    })
}

fn finite(v: &[f32], field: &str, what: &str) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::Wire {
            at: 0,
            reason: format!("{what}: {field} must be finite, got {v:?}"),
        })
    }
}

impl ClientMessage {
    /// Parses and checks one client message: at most
    /// [`MAX_CLIENT_MESSAGE`] bytes, a known type with exactly its fields,
    /// finite numbers and a positive radius.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let what = "client message";
        let m: Self = parse(text, MAX_CLIENT_MESSAGE, what)?;
        match &m {
            Self::Subscribe { centre, radius } => {
                finite(centre, "centre", what)?;
                finite(&[*radius], "radius", what)?;
                if *radius <= 0.0 {
                    return Err(Error::Wire {
                        at: 0,
                        reason: format!("{what}: radius must be positive, got {radius}"),
                    });
                }
            }
            Self::Input { velocity, turn, .. } => {
                finite(velocity, "velocity", what)?;
                finite(&[*turn], "turn", what)?;
            }
            Self::Ack { .. } => {}
            Self::Moves { moves, .. } => {
                if moves.len() > crate::world::moves::MAX_PER_MESSAGE {
                    return Err(Error::Wire {
                        at: 0,
                        reason: format!(
                            "{what}: {} moves, at most {} in one message",
                            moves.len(),
                            crate::world::moves::MAX_PER_MESSAGE
                        ),
                    });
                }
                finite(moves.as_flattened(), "moves", what)?;
            }
        }
        Ok(m)
    }

    pub fn to_json(&self) -> String {
        // Plain structs of numbers and strings: serialising cannot fail.
        serde_json::to_string(self).expect("client messages always serialise")
    }
}

impl ServerMessage {
    /// Parses and checks one server message (at most
    /// [`MAX_SERVER_MESSAGE`] bytes; a positive, finite tick rate).
    pub fn parse(text: &str) -> Result<Self, Error> {
        let what = "server message";
        let m: Self = parse(text, MAX_SERVER_MESSAGE, what)?;
        if let Self::Welcome { tick_hz, .. } = &m {
            if !(tick_hz.is_finite() && *tick_hz > 0.0) {
                return Err(Error::Wire {
                    at: 0,
                    reason: format!("{what}: tick_hz must be positive, got {tick_hz}"),
                });
            }
        }
        if let Self::Moved {
            position,
            orientation,
            velocity,
            ..
        } = &m
        {
            finite(position, "position", what)?;
            finite(orientation, "orientation", what)?;
            finite(velocity, "velocity", what)?;
            let q = glam::Quat::from_array(*orientation);
            if (q.length() - 1.0).abs() > 1e-3 {
                return Err(Error::Wire {
                    at: 0,
                    reason: format!("{what}: orientation must be a unit quaternion, got {q}"),
                });
            }
        }
        Ok(m)
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("server messages always serialise")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn client_messages_round_trip_in_their_documented_shape() {
        let cases = [
            (
                r#"{"type":"subscribe","centre":[1.0,0.0,-2.5],"radius":30.0}"#,
                ClientMessage::Subscribe {
                    centre: [1.0, 0.0, -2.5],
                    radius: 30.0,
                },
            ),
            (
                r#"{"type":"input","character":7,"token":"abc","velocity":[0.0,0.0,1.4],"turn":0.25}"#,
                ClientMessage::Input {
                    character: 7,
                    token: "abc".into(),
                    velocity: [0.0, 0.0, 1.4],
                    turn: 0.25,
                },
            ),
            (
                r#"{"type":"ack","tick":18446744073709551615}"#,
                ClientMessage::Ack { tick: u64::MAX },
            ),
            (
                r#"{"type":"moves","character":7,"token":"abc","seq":12,"moves":[[0.0,0.0,1.4,0.0],[0.0,0.0,1.4,-1.8]]}"#,
                ClientMessage::Moves {
                    character: 7,
                    token: "abc".into(),
                    seq: 12,
                    moves: vec![[0.0, 0.0, 1.4, 0.0], [0.0, 0.0, 1.4, -1.8]],
                },
            ),
        ];
        for (text, m) in cases {
            assert_eq!(ClientMessage::parse(text).unwrap(), m);
            assert_eq!(m.to_json(), text);
        }
    }

    #[test]
    fn bad_client_messages_are_refused_with_a_reason() {
        let bad = [
            (r#"{"type":"teleport","to":[0,0,0]}"#, "unknown variant"),
            (r#"{"type":"ack","tick":3,"extra":1}"#, "unknown field"),
            (r#"{"type":"ack"}"#, "missing field"),
            (r#"{"tick":3}"#, "missing field `type`"),
            (r#"{"type":"ack","tick":-1}"#, "invalid value"),
            (
                r#"{"type":"subscribe","centre":[0,0],"radius":1}"#,
                "invalid length",
            ),
            (
                r#"{"type":"subscribe","centre":[0,0,0],"radius":0}"#,
                "positive",
            ),
            (
                r#"{"type":"subscribe","centre":[0,0,1e39],"radius":1}"#,
                "finite",
            ),
            (
                r#"{"type":"input","character":1,"token":"t","velocity":[0,0,0],"turn":NaN}"#,
                "expected value",
            ),
            (r#"{"type":"ack","tick":3"#, "EOF"),
            (
                r#"{"type":"moves","character":1,"token":"t","seq":1,"moves":[[0,0,1e39,0]]}"#,
                "finite",
            ),
            (
                r#"{"type":"moves","character":1,"token":"t","seq":1,"moves":[[0,0,1]]}"#,
                "invalid length",
            ),
            ("", "EOF"),
        ];
        for (text, want) in bad {
            let e = ClientMessage::parse(text).unwrap_err();
            assert!(matches!(e, Error::Wire { .. }));
            let s = e.to_string();
            assert!(s.contains(want), "{text}: {s}");
        }
        let long = format!(
            r#"{{"type":"input","character":1,"token":"{}","velocity":[0,0,0],"turn":0}}"#,
            "x".repeat(MAX_CLIENT_MESSAGE)
        );
        let e = ClientMessage::parse(&long).unwrap_err().to_string();
        assert!(e.contains("at most 4096"), "{e}");
        // A syntax error's offset points at the problem (serde_json knows
        // no position for a field error inside a tagged message: 0).
        let e = ClientMessage::parse("{\"type\":\"ack\",\n\"tick\":3,,}").unwrap_err();
        let Error::Wire { at, .. } = e else { panic!() };
        assert_eq!(at, 24);
    }

    #[test]
    fn server_messages_round_trip() {
        let welcome = ServerMessage::Welcome {
            version: crate::wire::VERSION,
            world: 1,
            tick: 99,
            tick_hz: 60.0,
            terrain: crate::world::TerrainSpec::Flat,
            models: vec![ModelInfo {
                model: 0,
                name: "biped".into(),
                layout: crate::wire::test_support::layout().info(),
            }],
        };
        let text = welcome.to_json();
        assert!(
            text.starts_with(r#"{"type":"welcome","version":1,"world":1"#),
            "{text}"
        );
        assert_eq!(ServerMessage::parse(&text).unwrap(), welcome);
        let error = ServerMessage::Error {
            code: "bad_message".into(),
            message: "no".into(),
        };
        assert_eq!(
            error.to_json(),
            r#"{"type":"error","code":"bad_message","message":"no"}"#
        );
        assert_eq!(ServerMessage::parse(&error.to_json()).unwrap(), error);
        let moved = ServerMessage::Moved {
            character: 3,
            tick: 40,
            seq: 17,
            position: [0.1, 0.2, 1.0 / 3.0],
            orientation: [0.0, 0.38268343, 0.0, 0.9238795],
            velocity: [0.0, 0.0, 1.3],
        };
        // f32 survives JSON exactly: the client predicts from the server's
        // very floats.
        assert_eq!(ServerMessage::parse(&moved.to_json()).unwrap(), moved);
        let skewed = moved.to_json().replace("0.9238795", "2.0");
        assert!(ServerMessage::parse(&skewed).is_err());
        let zero_hz = text.replace("\"tick_hz\":60.0", "\"tick_hz\":0.0");
        assert!(ServerMessage::parse(&zero_hz).is_err());
        let extra = text.replace("\"name\"", "\"colour\":1,\"name\"");
        assert!(ServerMessage::parse(&extra).is_err());
    }
}
