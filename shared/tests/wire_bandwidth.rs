//! The wire format's acceptance figures (issue: "measure bytes per
//! character per tick for a 40-joint character, steady state, and the
//! largest joint rotation error after decoding; target ≤ 160 bytes and
//! ≤ 0.5°").
//!
//! A real character (RobotExpressive, 63 nodes of which its skins bind 43
//! joints; and the built-in biped) walks eval's `rough` and `circle`
//! scenarios with the real solver at 60 Hz. After a one-second warm-up
//! every tick is captured, quantised and encoded as one entry against the
//! state one tick back (a client acknowledging every frame at once) and
//! six ticks back (100 ms round trip), and as a keyframe; each entry is
//! decoded through a frame, by a client holding only what it decoded
//! itself, and must reproduce the server's state exactly. Sizes are whole
//! entries (length, id 1000, model, body), the frame header aside.
//!
//! `cargo test -p footfall --release --test wire_bandwidth -- --nocapture`
//! prints the figures.

mod common;

use footfall::{
    demo,
    eval::{self, Driver, ScenarioName},
    import,
    params::Params,
    rig::detect::detect,
    solver::{tick, Character, LegPhase, Locomotion},
    wire::{
        decode, encode_entry, rotation_error, Baselines, CharacterFrame, FrameWriter, Header,
        Layout, Quantized,
    },
};
use std::sync::Arc;

const ID: u32 = 1000;
const WARM_UP_TICKS: usize = 60;
/// The two acknowledgement lags measured, ticks.
const LAGS: [u64; 2] = [1, 6];

fn biped() -> Locomotion {
    let model = demo::build("biped", &Default::default()).unwrap().model;
    let rig = detect(&model).unwrap();
    Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap()
}

fn robot() -> Locomotion {
    let bytes = common::read_data("RobotExpressive.glb");
    let model = import::gltf::import(&bytes, &mut |_| None).unwrap();
    let rig = detect(&model).unwrap();
    Locomotion::analyse(Arc::new(model), rig, &Params::default()).unwrap()
}

#[derive(Default)]
struct Figures {
    /// Entry bytes per tick, per lag.
    delta: [Vec<usize>; 2],
    keyframe: Vec<usize>,
    max_rotation_deg: f64,
    max_root_deg: f64,
    /// Largest root and joint translation error, in their quanta
    /// (`unit`, `translation_quantum`).
    max_position: f32,
    ticks: usize,
    flights: usize,
}

fn mean(v: &[usize]) -> f64 {
    v.iter().sum::<usize>() as f64 / v.len().max(1) as f64
}

fn p99(v: &[usize]) -> usize {
    let mut s = v.to_vec();
    s.sort_unstable();
    s[(s.len() * 99 / 100).min(s.len() - 1)]
}

/// Walks `scenario` and measures every tick after the warm-up.
fn measure(loco: &Locomotion, scenario: ScenarioName, out: &mut Figures) {
    let layout = Layout::new(loco).unwrap();
    let scale = eval::Scale::of(loco).unwrap();
    let sk = &loco.model.skeleton;
    for run in eval::build(scenario, &scale).unwrap() {
        let mut ch = Character::new(loco).unwrap();
        let mut driver = Driver::new(&run.script, run.ground.as_ref(), run.up);
        let mut input = driver.input(eval::DT);
        // The server's record of what it sent, and the client's of what it
        // decoded: kept apart so that a mismatch cannot hide.
        let mut server = Baselines::new(8);
        let mut clients = [Baselines::new(8), Baselines::new(8)];
        let mut frame = CharacterFrame::default();
        let mut q = Quantized::rest(&layout);
        let mut writer = FrameWriter::new();
        let mut entry = Vec::new();
        let mut back = CharacterFrame::default();
        for t in 0u64.. {
            tick(loco, &mut ch, &input, run.ground.as_ref());
            // The wire carries no scales: they must stay at rest.
            for (j, (x, joint)) in ch.pose.locals().iter().zip(sk.joints()).enumerate() {
                assert!(
                    (x.scale - joint.rest.scale).abs().max_element() < 1e-4,
                    "joint {j} scaled to {} (rest {})",
                    x.scale,
                    joint.rest.scale
                );
            }
            frame.capture_into(&ch);
            q.from_frame_into(&frame, &layout);
            server.insert_from(t, ID, &q);
            if t as usize >= WARM_UP_TICKS {
                out.ticks += 1;
                out.flights += ch
                    .legs
                    .iter()
                    .filter(|l| l.phase == LegPhase::Flight)
                    .count();
                entry.clear();
                encode_entry(&mut entry, ID, 0, &q, &layout, None);
                out.keyframe.push(entry.len());
            }
            for (k, &lag) in LAGS.iter().enumerate() {
                // Before the warm-up ends the clients are still catching
                // up: keyframes until a baseline `lag` ticks back exists.
                let baseline = t
                    .checked_sub(lag)
                    .filter(|&b| clients[k].get(b, ID).is_some());
                let header = Header {
                    world: 1,
                    tick: t,
                    server_time_us: t * 16_667,
                    baseline,
                };
                let base = baseline.and_then(|b| server.get(b, ID));
                writer.begin(&header);
                writer.character(ID, 0, &q, &layout, base).unwrap();
                let bytes = writer.finish();
                let decoded = decode(bytes, &|_| Some(&layout), &|tk, id| clients[k].get(tk, id))
                    .unwrap_or_else(|e| panic!("tick {t} lag {lag}: {e}"));
                let c = &decoded.characters[0];
                assert_eq!(c.q, q, "tick {t} lag {lag}: decoded state differs");
                assert_eq!(c.keyframe, base.is_none());
                clients[k].record(&decoded);
                if t as usize >= WARM_UP_TICKS {
                    assert!(base.is_some(), "tick {t}: no baseline after the warm-up");
                    entry.clear();
                    encode_entry(&mut entry, ID, 0, &q, &layout, base);
                    out.delta[k].push(entry.len());
                    if k == 0 {
                        c.q.to_frame_into(&layout, &mut back);
                        for (a, b) in back.rotations.iter().zip(&frame.rotations) {
                            out.max_rotation_deg = out
                                .max_rotation_deg
                                .max(rotation_error(*a, *b).to_degrees());
                        }
                        out.max_root_deg = out.max_root_deg.max(
                            rotation_error(back.root_orientation, frame.root_orientation)
                                .to_degrees(),
                        );
                        let e = (back.root_position - frame.root_position)
                            .abs()
                            .max_element();
                        out.max_position = out.max_position.max(e / layout.unit);
                        for (j, (a, b)) in back
                            .translations
                            .iter()
                            .zip(&frame.translations)
                            .enumerate()
                        {
                            let e = (*a - *b).abs().max_element() / layout.translation_quantum(j);
                            out.max_position = out.max_position.max(e);
                        }
                    }
                }
            }
            if driver.finished() {
                break;
            }
            input = driver.step(eval::DT);
        }
    }
}

fn report(name: &str, loco: &Locomotion, f: &Figures) {
    let layout = Layout::new(loco).unwrap();
    println!(
        "{name}: {} joints, {} legs, {} motions, unit {} (leg {:.3}); {} ticks measured",
        layout.joints, layout.legs, layout.motions, layout.unit, loco.leg_length, f.ticks
    );
    for (k, lag) in LAGS.iter().enumerate() {
        println!(
            "  delta vs {lag} tick(s) back: mean {:.1} B, p99 {} B, max {} B per character per tick",
            mean(&f.delta[k]),
            p99(&f.delta[k]),
            f.delta[k].iter().max().unwrap()
        );
    }
    println!(
        "  keyframe: mean {:.1} B, max {} B",
        mean(&f.keyframe),
        f.keyframe.iter().max().unwrap()
    );
    println!(
        "  max joint rotation error {:.3}°, root {:.4}°, max position error {:.3} quanta",
        f.max_rotation_deg, f.max_root_deg, f.max_position
    );
}

fn check(name: &str, loco: &Locomotion) {
    let mut f = Figures::default();
    for s in [ScenarioName::Rough, ScenarioName::Circle] {
        measure(loco, s, &mut f);
    }
    report(name, loco, &f);
    // The character really walked (legs in flight, several seconds).
    assert!(f.ticks > 300, "{name}: {} ticks", f.ticks);
    assert!(f.flights > f.ticks / 4, "{name}: {} flights", f.flights);
    let one = mean(&f.delta[0]);
    assert!(
        one <= 160.0,
        "{name}: {one:.1} bytes per character per tick"
    );
    assert!(
        f.max_rotation_deg <= 0.5,
        "{name}: rotation error {}°",
        f.max_rotation_deg
    );
    // A longer round trip costs more, but stays below a keyframe.
    assert!(mean(&f.delta[1]) >= one);
    assert!(mean(&f.delta[1]) < mean(&f.keyframe));
    // Positions within half a quantum (plus float rounding at world
    // coordinates far from the origin).
    assert!(f.max_position <= 0.51, "{name}: {} quanta", f.max_position);
}

#[test]
fn robot_expressive_fits_the_bandwidth_and_error_bars() {
    check("RobotExpressive", &robot());
}

#[test]
fn biped_fits_the_bandwidth_and_error_bars() {
    check("biped", &biped());
}
