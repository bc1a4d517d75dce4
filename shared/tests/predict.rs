//! Client-side prediction against a server world, through a simulated
//! network: moves go up and echoes come down 100 ms late (plus jitter,
//! in uneven bursts), as from a browser over the internet. The client's
//! prediction of its own character must respond at once and agree with
//! the server's authoritative mover when the echo arrives.

use footfall::world::{
    demo, moves, terrain::demo_features, Controller, Mover, PlayerInput, Prediction,
};
use glam::{Quat, Vec3};
use std::collections::VecDeque;
use std::sync::Arc;

const DT: f32 = 1.0 / 60.0;
/// One-way latency, ticks (100 ms).
const LATENCY: u64 = 6;

/// The player's keys over time: (seconds, forward, turn).
const SCRIPT: &[(f32, f32, f32)] = &[
    (1.0, 0.0, 0.0),
    (3.0, 1.0, 0.0),
    (2.5, 1.0, 1.2),
    (1.5, 0.0, 0.0),
    (2.0, -0.5, 0.0),
    (3.0, 1.0, -1.8),
    (1.0, 0.0, 0.0),
];

fn keys_at(t: f32) -> (f32, f32) {
    let mut start = 0.0;
    for &(len, f, turn) in SCRIPT {
        if t < start + len {
            return (f, turn);
        }
        start += len;
    }
    (0.0, 0.0)
}

fn script_seconds() -> f32 {
    SCRIPT.iter().map(|s| s.0).sum()
}

/// A player's input as the viewer's keys make it: along the heading.
fn input(m: &Mover, forward: f32, turn: f32, speed: f32) -> PlayerInput {
    let up = m.orientation * Vec3::Y;
    let f = m.orientation * Vec3::Z;
    let f = (f - up * f.dot(up)).normalize_or_zero();
    PlayerInput {
        velocity: f * forward * speed,
        turn,
    }
}

struct Net {
    up: VecDeque<(u64, u64, Vec<PlayerInput>)>,
    down: VecDeque<(u64, u64, Mover)>,
}

struct Run {
    errors: Vec<f32>,
    shifts: Vec<f32>,
    /// Ticks from a key change to the predicted root moving.
    responses: Vec<u64>,
    server_travel: f32,
    max_pending: usize,
    final_gap: f32,
}

/// Plays the script. `silent` (ticks) is a stretch where the page stops
/// (a hidden tab): it neither steps nor sends.
fn play(silent: Option<std::ops::Range<u64>>) -> Run {
    let (mut w, slots) = demo::world(3).unwrap();
    let biped = slots.iter().find(|s| s.0 == "biped").unwrap().1;
    let loco = w.models()[biped].clone();
    let speed = footfall::eval::Scale::of(&loco).unwrap().walk_speed();
    // On the rough patch: the mover's raycasts see varied ground.
    let start = demo_features().rough + Vec3::new(-1.0, 0.0, 0.0);
    let id = w
        .spawn(biped, start, Quat::IDENTITY, Controller::player())
        .unwrap();
    w.queue_moves(id, 1, &[]).unwrap();
    w.step(DT);
    let first = w.agent(id).unwrap().mover;
    let mut client = Prediction::new(loco, first, 0).unwrap();
    let (ground, up) = w.terrain().build().unwrap();
    let mut net = Net {
        up: VecDeque::new(),
        down: VecDeque::new(),
    };
    let mut run = Run {
        errors: vec![],
        shifts: vec![],
        responses: vec![],
        server_travel: 0.0,
        max_pending: 0,
        final_gap: 0.0,
    };
    let mut batch: Vec<PlayerInput> = Vec::new();
    let mut batch_seq = 1;
    let mut last_keys = (0.0, 0.0);
    let mut waiting_response: Option<u64> = None;
    let mut last_echo = None;
    let ticks = (script_seconds() / DT) as u64 + 120;
    for t in 0..ticks {
        let quiet = silent.as_ref().is_some_and(|s| s.contains(&t));
        // The page: keys → one predicted move → sent in uneven bursts.
        if !quiet {
            let keys = keys_at(t as f32 * DT);
            let before = client.mover().position;
            let mv = input(client.mover(), keys.0, keys.1, speed);
            if keys != last_keys && keys.0 != 0.0 {
                waiting_response = Some(t);
            }
            last_keys = keys;
            let seq = client.step(mv, ground.as_ref(), up, DT);
            if batch.is_empty() {
                batch_seq = seq;
            }
            batch.push(mv);
            if let Some(t0) = waiting_response {
                if client.mover().position.distance(before) > 1e-5 {
                    run.responses.push(t - t0);
                    waiting_response = None;
                }
            }
            if t % 3 != 1 || batch.len() >= moves::MAX_PER_MESSAGE {
                let jitter = (t * 7919) % 3;
                net.up
                    .push_back((t + LATENCY + jitter, batch_seq, std::mem::take(&mut batch)));
            }
        }
        // The server: what arrived, one tick, the echo.
        while net.up.front().is_some_and(|m| m.0 <= t) {
            let (_, seq, moves) = net.up.pop_front().unwrap();
            w.queue_moves(id, seq, &moves).unwrap();
        }
        w.step(DT);
        let a = w.agent(id).unwrap();
        let Controller::Player(p) = &a.controller else {
            panic!()
        };
        let echo = (p.moves.applied(), a.mover);
        if last_echo != Some(echo) {
            last_echo = Some(echo);
            // Delivery keeps order (TCP): never before the previous one.
            let due = (t + LATENCY + (t * 104729) % 3).max(net.down.back().map_or(0, |d| d.0));
            net.down.push_back((due, echo.0, echo.1));
        }
        run.server_travel = run
            .server_travel
            .max(a.mover.position.distance(first.position));
        // The page again: the server's word, late.
        if !quiet {
            while net.down.front().is_some_and(|m| m.0 <= t) {
                let (_, seq, mover) = net.down.pop_front().unwrap();
                let c = client.reconcile(seq, mover, ground.as_ref(), up, DT);
                if let Some(e) = c.error {
                    run.errors.push(e);
                }
                run.shifts.push(c.shift);
            }
            run.max_pending = run.max_pending.max(client.pending());
        }
    }
    let server = w.agent(id).unwrap();
    run.final_gap = server.mover.position.distance(client.mover().position);
    // What the client draws is the solver's character on its prediction.
    assert!(client.character().root_position.is_finite());
    run
}

fn max(v: &[f32]) -> f32 {
    v.iter().copied().fold(0.0, f32::max)
}

#[test]
fn the_prediction_responds_at_once_and_agrees_with_the_server_through_100_ms_of_latency() {
    let r = play(None);
    assert!(
        r.server_travel > 5.0,
        "the server's character walked: {}",
        r.server_travel
    );
    assert!(r.errors.len() > 500, "reconciled {} times", r.errors.len());
    // Same code, same terrain, same moves: the server lands where the
    // client predicted (float noise at most), so nothing is corrected.
    let (e, s) = (max(&r.errors), max(&r.shifts));
    println!(
        "{} reconciliations: largest error {e:.2e} m, largest correction {s:.2e} m, up to {} moves pending",
        r.errors.len(),
        r.max_pending
    );
    assert!(e < 1e-4, "prediction error {e} m");
    assert!(s < 1e-4, "correction {s} m");
    // 100 ms each way and bursts: a dozen or more moves in flight.
    assert!(r.max_pending >= 2 * LATENCY as usize, "{}", r.max_pending);
    // Every key press moved the predicted root on its very tick.
    assert!(!r.responses.is_empty());
    assert!(r.responses.iter().all(|&d| d == 0), "{:?}", r.responses);
    assert!(r.final_gap < 1e-4, "{}", r.final_gap);
}

#[test]
fn a_silent_client_is_stood_still_by_the_server_and_corrected_smoothly_when_back() {
    // Walking forward from 1 s; silent from 2 s for 2 s.
    let r = play(Some(120..240));
    let big = max(&r.shifts);
    println!("after 2 s of silence: one correction of {big:.3} m");
    // The server stood it still after a second of silence; the client
    // had kept its last prediction (it did not step either): the echo
    // pulls it to where the server has it.
    assert!(big > 1e-3, "{big}");
    // Afterwards they agree again.
    assert!(r.final_gap < 1e-4, "{}", r.final_gap);
}

#[test]
fn a_smoothed_correction_fades_out_of_the_drawn_root() {
    let (mut w, slots) = demo::world(3).unwrap();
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
    w.step(DT);
    let m = w.agent(id).unwrap().mover;
    let (ground, up) = w.terrain().build().unwrap();
    let mut p = Prediction::new(Arc::clone(&loco), m, 0).unwrap();
    for _ in 0..30 {
        p.step(PlayerInput::default(), ground.as_ref(), up, DT);
    }
    // The server says it is 5 cm to the side.
    let mut told = *p.mover();
    told.position += Vec3::new(0.05, 0.0, 0.0);
    let c = p.reconcile(30, told, ground.as_ref(), up, DT);
    assert!((c.shift - 0.05).abs() < 1e-4, "{c:?}");
    assert!((p.offset() - 0.05).abs() < 1e-4);
    let root = p.character().root_position;
    p.step(PlayerInput::default(), ground.as_ref(), up, DT);
    // The drawn root moved only a fraction of it this tick.
    let moved = p.character().root_position.distance(root);
    assert!(moved < 0.02, "{moved}");
    for _ in 0..60 {
        p.step(PlayerInput::default(), ground.as_ref(), up, DT);
    }
    assert!(p.offset() < 1e-3, "{}", p.offset());
}
