//! Worlds over HTTP and the pose stream over a real WebSocket: the demo
//! world runs, a player character spawned over HTTP is driven over the
//! socket and seen moving in the stream, a client without its token
//! cannot drive it, bad messages are refused and repeated ones close the
//! socket, deleting needs the token, and /metrics moves.

use footfall::wire::{ClientMessage, ServerMessage};
use footfall_tests::{http, metric, stream::Client, Server};
use glam::Vec3;
use serde_json::{json, Value};

fn get(url: &str) -> Value {
    http()
        .get(url)
        .call()
        .expect("GET")
        .body_mut()
        .read_json()
        .expect("JSON")
}

fn spawn(s: &Server, world: u32, body: Value) -> (u16, Value) {
    let mut r = http()
        .post(format!("{}/api/v1/worlds/{world}/characters", s.url))
        .send_json(body)
        .expect("POST");
    (r.status().as_u16(), r.body_mut().read_json().expect("JSON"))
}

/// Root position of character `id` in a decoded frame.
fn position_in(c: &Client, f: &footfall::wire::DecodedFrame, id: u32) -> Option<Vec3> {
    let e = f.characters.iter().find(|e| e.id == id)?;
    Some(e.q.to_frame(c.layouts.get(&e.model)?).root_position)
}

/// Waits until world `id` has stepped (the first tick follows the start).
fn wait_running(s: &Server, id: u32) {
    for _ in 0..200 {
        let w = get(&format!("{}/api/v1/worlds/{id}", s.url));
        if w["tick"].as_u64().unwrap_or(0) > 0 {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    panic!("world {id} never ticked");
}

#[test]
fn the_demo_world_runs_and_streams() {
    let s = Server::start(&[]);
    wait_running(&s, 1);
    let worlds = get(&format!("{}/api/v1/worlds", s.url));
    let demo = &worlds.as_array().unwrap()[0];
    assert_eq!(demo["id"], 1);
    assert_eq!(demo["terrain"]["kind"], "demo");
    assert!(demo["characters"].as_u64().unwrap() >= 6, "{demo}");
    let detail = get(&format!("{}/api/v1/worlds/1", s.url));
    let list = detail["character_list"].as_array().unwrap();
    let models: Vec<&str> = list.iter().map(|c| c["model"].as_str().unwrap()).collect();
    for m in ["biped", "quadruped", "hexapod"] {
        assert!(models.contains(&m), "{models:?}");
    }
    let controllers: Vec<&str> = list
        .iter()
        .map(|c| c["controller"].as_str().unwrap())
        .collect();
    assert!(
        controllers.contains(&"path") && controllers.contains(&"wander"),
        "{controllers:?}"
    );

    let mut c = Client::connect(&s.url, 1);
    let Some(ServerMessage::Welcome {
        world,
        tick_hz,
        models,
        ..
    }) = c.texts.first().cloned()
    else {
        panic!("no welcome: {:?}", c.texts)
    };
    assert_eq!((world, tick_hz), (1, 60.0));
    assert_eq!(models.len(), 3);
    let mut ticks = Vec::new();
    let mut deltas = 0;
    let mut seen = 0;
    c.for_ticks(90, |f| {
        ticks.push(f.header.tick);
        deltas += f.characters.iter().filter(|e| !e.keyframe).count();
        seen = f.characters.len();
    });
    // A frame per tick (this client keeps up), ticks increasing, and after
    // the first acknowledgements the frames are deltas.
    assert!(ticks.len() >= 30, "{} frames over 90 ticks", ticks.len());
    assert!(ticks.windows(2).all(|w| w[1] > w[0]), "{ticks:?}");
    assert!(deltas > ticks.len() * 3, "only {deltas} delta entries");
    assert!(seen >= 6);
    // The characters move: compare positions over a second.
    let at = |c: &mut Client| -> Vec<(u32, Vec3)> {
        let mut out = Vec::new();
        c.for_ticks(6, |_| {});
        while out.is_empty() {
            if let Some(footfall_tests::stream::Got::Frame(f)) = c.read() {
                out = f
                    .characters
                    .iter()
                    .map(|e| (e.id, e.q.to_frame(&c.layouts[&e.model]).root_position))
                    .collect();
            }
        }
        out
    };
    let a = at(&mut c);
    c.for_ticks(60, |_| {});
    let b = at(&mut c);
    let moved = a
        .iter()
        .filter(|(id, p)| b.iter().any(|(j, q)| j == id && q.distance(*p) > 0.2))
        .count();
    assert!(
        moved >= 3,
        "only {moved} of {} characters moved in a second",
        a.len()
    );
}

#[test]
fn a_player_is_driven_over_the_socket_and_only_with_its_token() {
    let s = Server::start(&["--demo", "false"]);
    let world = s.create_world(json!({"kind": "flat"}));
    // Watching before anything is in the world: the model arrives in a
    // `models` message before the first frame that needs it.
    let mut early = Client::connect(&s.url, world);
    let (status, body) = spawn(
        &s,
        world,
        json!({"model": "biped", "position": [0, 0, 0], "controller": "player"}),
    );
    assert_eq!(status, 201, "{body}");
    let id = body["id"].as_u64().unwrap() as u32;
    let token = body["control_token"].as_str().unwrap().to_owned();
    assert!(token.len() >= 32);

    let mut driver = Client::connect(&s.url, world);
    let mut stranger = Client::connect(&s.url, world);
    let mut start = None;
    driver.for_ticks(30, |_| {});
    while start.is_none() {
        if let Some(footfall_tests::stream::Got::Frame(f)) = driver.read() {
            start = position_in(&driver, &f, id);
        }
    }
    let start = start.unwrap();
    let mut early_saw = None;
    for _ in 0..2000 {
        if let Some(footfall_tests::stream::Got::Frame(f)) = early.read() {
            if let Some(p) = position_in(&early, &f, id) {
                early_saw = Some(p);
                break;
            }
        }
    }
    assert!(
        early_saw.is_some(),
        "the early client never decoded the character"
    );
    assert!(
        early
            .texts
            .iter()
            .any(|m| matches!(m, ServerMessage::Models { models } if models.len() == 1)),
        "{:?}",
        early.texts
    );
    drop(early);
    // The stranger tries to push it sideways with a made-up token.
    stranger.send(&ClientMessage::Input {
        character: id,
        token: "0".repeat(32),
        velocity: [1.5, 0.0, 0.0],
        turn: 0.0,
    });
    match stranger.next_text(600) {
        Some(ServerMessage::Error { code, .. }) => assert_eq!(code, "unauthorized"),
        other => panic!("expected an error, got {other:?}"),
    }
    // The owner walks it forward (+z) for a second.
    driver.send(&ClientMessage::Input {
        character: id,
        token: token.clone(),
        velocity: [0.0, 0.0, 1.2],
        turn: 0.0,
    });
    // 1.2 s of simulation after the input reached the world.
    let sent_at = get(&format!("{}/api/v1/worlds/{world}", s.url))["tick"]
        .as_u64()
        .unwrap();
    let f = driver.until_tick(sent_at + 72);
    let seen = position_in(&driver, &f, id).unwrap();
    assert!(seen.z - start.z > 0.6, "moved from {start} to {seen}");
    assert!(
        (seen.x - start.x).abs() < 0.05,
        "the stranger moved it sideways: {start} → {seen}"
    );
    // The stranger saw it move too (it streams, it just cannot drive).
    // (Its socket holds the frames it has not read yet: read on until the
    // recent ones.)
    let mut stranger_saw = start;
    for _ in 0..2000 {
        if let Some(footfall_tests::stream::Got::Frame(f)) = stranger.read() {
            if let Some(p) = position_in(&stranger, &f, id) {
                stranger_saw = p;
                if p.z > start.z + 0.6 {
                    break;
                }
            }
        }
    }
    assert!(stranger_saw.z > start.z + 0.6, "{start} → {stranger_saw}");

    // Deleting needs the token.
    let url = format!("{}/api/v1/worlds/{world}/characters/{id}", s.url);
    let r = http().delete(&url).call().unwrap();
    assert_eq!(r.status().as_u16(), 401);
    let r = http()
        .delete(&url)
        .header("Authorization", "Bearer nope")
        .call()
        .unwrap();
    assert_eq!(r.status().as_u16(), 403);
    let r = http()
        .delete(&url)
        .header("Authorization", &format!("Bearer {token}"))
        .call()
        .unwrap();
    assert_eq!(r.status().as_u16(), 204);
    let detail = get(&format!("{}/api/v1/worlds/{world}", s.url));
    std::thread::sleep(std::time::Duration::from_millis(100));
    let detail2 = get(&format!("{}/api/v1/worlds/{world}", s.url));
    assert!(
        detail2["character_list"].as_array().unwrap().is_empty(),
        "{detail} {detail2}"
    );
    // The stream says it was removed.
    let mut removed = false;
    for _ in 0..120 {
        if let Some(footfall_tests::stream::Got::Frame(f)) = driver.read() {
            if f.removed.contains(&id) {
                removed = true;
                break;
            }
        }
    }
    assert!(
        removed,
        "the stream never listed the deleted character as removed"
    );
}

#[test]
fn bad_requests_and_bad_messages_are_refused_and_the_server_keeps_serving() {
    let mut s = Server::start(&[]);
    let bad_bodies = [
        (json!({"terrain": {"kind": "lava"}}), 400),
        (json!({"terrain": {"kind": "planet", "radius": -1}}), 422),
        (
            json!({"terrain": {"kind": "heightfield", "columns": 100000, "rows": 100000, "cell": 1, "heights": []}}),
            422,
        ),
        (json!({"nope": 1}), 400),
    ];
    for (body, want) in bad_bodies {
        let mut r = http()
            .post(format!("{}/api/v1/worlds", s.url))
            .send_json(&body)
            .unwrap();
        assert_eq!(r.status().as_u16(), want, "{body}");
        let e: Value = r.body_mut().read_json().unwrap();
        assert!(e["error"]["message"].as_str().unwrap().len() > 5, "{e}");
    }
    for (body, want) in [
        (
            json!({"model": "dragon", "position": [0, 0, 0], "controller": "player"}),
            404,
        ),
        (
            json!({"model": "biped", "position": [0, 0, 0], "controller": "fly"}),
            400,
        ),
        (
            json!({"model": "biped", "position": [1e30, 0, 0], "controller": "wander"}),
            400,
        ),
        (
            json!({"model": "../../etc/passwd", "position": [0, 0, 0], "controller": "player"}),
            404,
        ),
    ] {
        let (status, e) = spawn(&s, 1, body.clone());
        assert_eq!(status, want, "{body} → {e}");
    }
    let (status, _) = spawn(
        &s,
        99,
        json!({"model": "biped", "position": [0, 0, 0], "controller": "player"}),
    );
    assert_eq!(status, 404);
    let r = http()
        .get(format!("{}/api/v1/worlds/99/stream", s.url))
        .call()
        .unwrap();
    assert_eq!(r.status().as_u16(), 404);

    let mut c = Client::connect(&s.url, 1);
    let refusals = [
        tungstenite::Message::Text("not json".into()),
        tungstenite::Message::Text(r#"{"type":"teleport"}"#.into()),
        tungstenite::Message::Text(r#"{"type":"subscribe","centre":[0,0,0],"radius":-5}"#.into()),
        tungstenite::Message::Text(format!(r#"{{"type":"ack","tick":{}}}"#, u64::MAX).into()),
        tungstenite::Message::Text(
            format!(
                r#"{{"type":"subscribe","centre":[0,0,0],"radius":1,"pad":"{}"}}"#,
                "x".repeat(5000)
            )
            .into(),
        ),
        tungstenite::Message::Binary(vec![1, 2, 3].into()),
    ];
    let mut codes = Vec::new();
    for m in refusals {
        c.send_raw(m).unwrap();
        match c.next_text(600) {
            Some(ServerMessage::Error { code, message }) => {
                assert!(!message.is_empty());
                codes.push(code);
            }
            other => panic!("expected an error, got {other:?}"),
        }
    }
    assert!(codes.contains(&"too_large".to_owned()), "{codes:?}");
    assert!(codes.contains(&"unexpected_binary".to_owned()), "{codes:?}");
    // A stream of garbage ends with a close, code 1008.
    c.ack = false;
    let mut closed_with = None;
    'outer: for _ in 0..40 {
        if c.send_raw(tungstenite::Message::Text("{".into())).is_err() {
            break;
        }
        // Read up to this message's error reply (or the close).
        for _ in 0..2000 {
            match c.socket.read() {
                Ok(tungstenite::Message::Close(f)) => {
                    closed_with = f.map(|f| u16::from(f.code));
                    break 'outer;
                }
                Ok(tungstenite::Message::Text(_)) => break,
                Ok(_) => {}
                Err(_) => break 'outer,
            }
        }
    }
    assert_eq!(closed_with, Some(1008));
    // An oversized message closes at the protocol level; either way the
    // server goes on.
    let mut c2 = Client::connect(&s.url, 1);
    let _ = c2.send_raw(tungstenite::Message::Text("x".repeat(200_000).into()));
    assert!(s.alive());
    let r = http().get(format!("{}/healthz", s.url)).call().unwrap();
    assert_eq!(r.status().as_u16(), 200);
    let mut c3 = Client::connect(&s.url, 1);
    c3.for_ticks(18, |_| {});
    assert!(c3.frames > 5);
}

#[test]
fn metrics_are_scraped_and_the_tick_histogram_moves() {
    let s = Server::start(&[]);
    let value = |text: &str, name: &str| -> f64 {
        let v = metric(text, name);
        assert!(!v.is_nan(), "no {name} in:\n{text}");
        v
    };
    let mut c = Client::connect(&s.url, 1);
    let tick = |s: &Server| {
        get(&format!("{}/api/v1/worlds/1", s.url))["tick"]
            .as_u64()
            .unwrap()
    };
    c.until_tick(tick(&s) + 5);
    let a = s.metrics();
    c.until_tick(tick(&s) + 30);
    let b = s.metrics();
    let count = "footfall_tick_duration_seconds_count";
    assert!(value(&b, count) > value(&a, count) + 10.0, "{a}\n---\n{b}");
    assert!(value(&b, "footfall_frames_sent_total") > value(&a, "footfall_frames_sent_total"));
    assert!(value(&b, "footfall_bytes_sent_total") > value(&a, "footfall_bytes_sent_total"));
    assert!(value(&b, "footfall_connections") >= 1.0);
    assert!(value(&b, "footfall_characters") >= 6.0);
    for name in [
        "footfall_ticks_overrun_total",
        "footfall_frames_dropped_total",
        "footfall_ticks_shed_total",
    ] {
        value(&b, name);
    }
    assert!(
        b.contains("footfall_tick_duration_seconds_bucket{le=\"0.0167\"}"),
        "{b}"
    );
}

#[test]
fn options_come_from_a_config_file_under_the_flags() {
    let dir = footfall_tests::scratch_dir("serve-config");
    let cfg = dir.join("footfall.json");
    std::fs::write(&cfg, r#"{"tick_hz": 30, "demo": true}"#).unwrap();
    let s = Server::start(&["--config", cfg.to_str().unwrap()]);
    let w = get(&format!("{}/api/v1/worlds", s.url));
    assert_eq!(w[0]["tick_hz"], 30.0);
    drop(s);
    // A flag beats the file.
    let s = Server::start(&["--config", cfg.to_str().unwrap(), "--tick-hz", "20"]);
    let w = get(&format!("{}/api/v1/worlds", s.url));
    assert_eq!(w[0]["tick_hz"], 20.0);
    // An unknown option in the file is an error naming it.
    std::fs::write(&cfg, r#"{"tick_rate": 30}"#).unwrap();
    let out = footfall_tests::footfall(&["serve", "--config", cfg.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("tick_rate"));
}

#[test]
fn a_client_that_stops_reading_loses_frames_not_memory() {
    let s = Server::start(&["--demo", "false"]);
    let world = s.create_world(json!({"kind": "flat"}));
    // Enough characters that unread frames fill the socket's buffers in
    // a few seconds (keyframes: this client never acknowledges).
    for i in 0..400 {
        let (status, body) = spawn(
            &s,
            world,
            json!({"model": "biped", "position": [(i % 20) as f32 * 2.0, 0, (i / 20) as f32 * 2.0],
                   "controller": "wander", "radius": 2.0, "seed": i}),
        );
        assert_eq!(status, 201, "{body}");
    }
    let mut slow = Client::connect_with(&s.url, world, Some(64 * 1024));
    slow.ack = false;
    let dropped = |s: &Server| metric(&s.metrics(), "footfall_frames_dropped_total");
    let before = dropped(&s);
    let rss0 = s.rss_bytes().unwrap();
    std::thread::sleep(std::time::Duration::from_secs(10));
    let rss1 = s.rss_bytes().unwrap();
    // The server did not buffer those frames for it: its memory stayed
    // within a few megabytes of where it was.
    assert!(
        rss1 < rss0 + 64 * 1024 * 1024,
        "server memory went from {rss0} to {rss1} bytes"
    );
    // Reading again, the client catches up with the world instead of
    // replaying everything it missed.
    let now = get(&format!("{}/api/v1/worlds/{world}", s.url))["tick"]
        .as_u64()
        .unwrap();
    let mut newest = 0;
    for _ in 0..3000 {
        if let Some(footfall_tests::stream::Got::Frame(f)) = slow.read() {
            newest = f.header.tick;
            if newest >= now {
                break;
            }
        }
    }
    assert!(
        newest >= now,
        "the slow client never caught up ({newest} < {now})"
    );
    // What it missed was dropped from its queue, and counted (when its
    // task next looked at the queue).
    let after = dropped(&s);
    assert!(
        after > before + 10.0,
        "frames dropped went from {before} to {after} for a client that read nothing for 10 s"
    );
}
