//! A predicting client against a real server: it drives its character by
//! numbered moves over the socket, predicts it with the library's
//! `Prediction`, and reconciles with the server's `moved` echoes. The
//! server's authoritative mover lands where the client predicted; moves
//! with a gap or a stranger's token are refused.

use footfall::{
    eval::Scale,
    wire::{ClientMessage, ServerMessage},
    world::{demo, Mover, PlayerInput, Prediction, TerrainSpec},
};
use footfall_tests::{
    http,
    stream::{Client, Got},
    Server,
};
use glam::{Quat, Vec3};
use serde_json::json;
use std::sync::Arc;

const DT: f32 = 1.0 / 60.0;

fn moved(m: &ServerMessage, leg: f32) -> Option<(u32, u64, Mover)> {
    match *m {
        ServerMessage::Moved {
            character,
            seq,
            position,
            orientation,
            velocity,
            ..
        } => Some((
            character,
            seq,
            Mover {
                position: Vec3::from(position),
                orientation: Quat::from_array(orientation),
                local_velocity: Vec3::from(velocity),
                leg,
            },
        )),
        _ => None,
    }
}

/// The next error message, past frames and echoes.
fn next_error(c: &mut Client) -> Option<ServerMessage> {
    for _ in 0..600 {
        if let Got::Text = c.read()? {
            let m = c.texts.last()?;
            if matches!(m, ServerMessage::Error { .. }) {
                return Some(m.clone());
            }
        }
    }
    None
}

#[test]
fn the_server_lands_where_the_client_predicted_and_refuses_bad_moves() {
    let s = Server::start(&["--demo", "false"]);
    let world = s.create_world(json!({"kind": "demo", "seed": 3}));
    let mut r = http()
        .post(format!("{}/api/v1/worlds/{world}/characters", s.url))
        .send_json(json!({"model": "biped", "position": [-1.5, 0, 1.5], "controller": "player"}))
        .expect("POST");
    assert_eq!(r.status().as_u16(), 201);
    let body: serde_json::Value = r.body_mut().read_json().unwrap();
    let id = body["id"].as_u64().unwrap() as u32;
    let token = body["control_token"].as_str().unwrap().to_owned();

    let mut c = Client::connect(&s.url, world);
    let terrain: TerrainSpec = match &c.texts[0] {
        ServerMessage::Welcome { terrain, .. } => terrain.clone(),
        other => panic!("{other:?}"),
    };
    let (ground, up) = terrain.build().unwrap();
    let loco = Arc::new(demo::builtin("biped").unwrap());
    let leg = loco.leg_length;
    let speed = Scale::of(&loco).unwrap().walk_speed();

    // Claim the character: the echo of "no moves yet" starts the
    // prediction.
    c.send(&ClientMessage::Moves {
        character: id,
        token: token.clone(),
        seq: 1,
        moves: vec![],
    });
    let mut prediction = None;
    for _ in 0..600 {
        if let Some(Got::Text) = c.read() {
            if let Some((who, seq, m)) = c.texts.last().and_then(|t| moved(t, leg)) {
                assert_eq!((who, seq), (id, 0));
                prediction = Some(Prediction::new(loco.clone(), m, seq).unwrap());
                break;
            }
        }
    }
    let mut p = prediction.expect("an echo of the claimed character");
    let start = p.mover().position;

    // Three seconds: walk, turn left while walking, stop. One move per
    // server frame, sent in pairs.
    let mut batch = Vec::new();
    let mut first = p.next_seq();
    let (mut errors, mut shifts) = (Vec::new(), Vec::new());
    let mut frames = 0;
    let mut last_seq = 0;
    while frames < 240 || p.pending() > 0 {
        match c.read().expect("the stream") {
            Got::Frame(_) => {
                frames += 1;
                if frames > 400 {
                    panic!("the server never caught up: {} pending", p.pending());
                }
                if frames <= 180 {
                    let turn = if frames > 90 { 1.2 } else { 0.0 };
                    let forward = if frames <= 150 { 1.0 } else { 0.0 };
                    let o = p.mover().orientation;
                    let f = (o * Vec3::Z).with_y(0.0).normalize_or_zero();
                    let mv = PlayerInput {
                        velocity: f * forward * speed,
                        turn,
                    };
                    let seq = p.step(mv, ground.as_ref(), up, DT);
                    if batch.is_empty() {
                        first = seq;
                    }
                    batch.push([mv.velocity.x, mv.velocity.y, mv.velocity.z, mv.turn]);
                    if batch.len() == 2 || frames == 180 {
                        c.send(&ClientMessage::Moves {
                            character: id,
                            token: token.clone(),
                            seq: first,
                            moves: std::mem::take(&mut batch),
                        });
                    }
                }
            }
            Got::Text => {
                let m = c.texts.last().unwrap();
                if let Some((who, seq, server)) = moved(m, leg) {
                    assert_eq!(who, id);
                    assert!(seq >= last_seq, "echoes in order: {seq} after {last_seq}");
                    last_seq = seq;
                    let k = p.reconcile(seq, server, ground.as_ref(), up, DT);
                    errors.extend(k.error);
                    shifts.push(k.shift);
                } else if let ServerMessage::Error { code, message } = m {
                    panic!("refused: {code}: {message}");
                }
            }
        }
    }
    assert_eq!(last_seq, 180, "the server applied every move");
    let travelled = p.mover().position.distance(start);
    assert!(travelled > 2.0, "walked {travelled}");
    let e = errors.iter().copied().fold(0.0, f32::max);
    let sh = shifts.iter().copied().fold(0.0, f32::max);
    println!(
        "{} echoes, walked {travelled:.2} m: largest prediction error {e:.2e} m, largest correction {sh:.2e} m",
        errors.len()
    );
    assert!(errors.len() >= 60, "{}", errors.len());
    assert!(e < 1e-4 && sh < 1e-4, "error {e}, correction {sh}");

    // A gap in the numbering is refused (by the world, back on the socket).
    c.send(&ClientMessage::Moves {
        character: id,
        token: token.clone(),
        seq: 1000,
        moves: vec![[0.0; 4]],
    });
    match next_error(&mut c) {
        Some(ServerMessage::Error { code, message }) => {
            assert_eq!(code, "moves_refused");
            assert!(message.contains("missing"), "{message}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    // A claim resumes the numbering further on (as after moves lost with
    // an old socket): the next move is applied and echoed under its number.
    c.send(&ClientMessage::Moves {
        character: id,
        token: token.clone(),
        seq: 1000,
        moves: vec![],
    });
    c.send(&ClientMessage::Moves {
        character: id,
        token: token.clone(),
        seq: 1000,
        moves: vec![[0.0, 0.0, 0.0, 0.5]],
    });
    let mut resumed = false;
    for _ in 0..600 {
        if let Some(Got::Text) = c.read() {
            match c.texts.last() {
                Some(ServerMessage::Moved { seq: 1000, .. }) => {
                    resumed = true;
                    break;
                }
                Some(ServerMessage::Error { code, message }) => {
                    panic!("the resumed move was refused: {code}: {message}")
                }
                _ => {}
            }
        }
    }
    assert!(resumed, "no echo of move 1000");
    // A stranger's token is refused before anything is queued.
    let mut stranger = Client::connect(&s.url, world);
    stranger.send(&ClientMessage::Moves {
        character: id,
        token: "f".repeat(32),
        seq: 181,
        moves: vec![[0.0, 0.0, 1.0, 0.0]],
    });
    match next_error(&mut stranger) {
        Some(ServerMessage::Error { code, .. }) => assert_eq!(code, "unauthorized"),
        other => panic!("expected an error, got {other:?}"),
    }
    // Too many moves in one message: refused when parsed.
    let many = format!(
        r#"{{"type":"moves","character":{id},"token":"{token}","seq":181,"moves":[{}]}}"#,
        vec!["[0,0,0,0]"; 17].join(",")
    );
    c.send_raw(tungstenite::Message::Text(many.into())).unwrap();
    match next_error(&mut c) {
        Some(ServerMessage::Error { code, message }) => {
            assert_eq!(code, "malformed");
            assert!(message.contains("at most 16"), "{message}");
        }
        other => panic!("expected an error, got {other:?}"),
    }
}
