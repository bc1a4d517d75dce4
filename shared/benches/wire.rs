//! The wire format's cost for one character (RobotExpressive: 63 skeleton
//! nodes on the wire, walking eval's `rough` scenario with the solver):
//! what the server pays per character and client, and the viewer per
//! character, each tick.
//!
//! `cargo bench -p footfall --bench wire`. Groups:
//! - `wire/quantize`: `Quantized::from_frame_into` (capture aside).
//! - `wire/encode/{delta,keyframe}`: `encode_entry` against the previous
//!   tick's state, or as a keyframe.
//! - `wire/decode/{delta,keyframe}`: `decode_into` of a one-entry frame.
//!
//! The two states are from ticks 89 and 90 of the walk (after a 1.5 s
//! warm-up); setup is outside the timed closures.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use footfall::{
    eval::{self, Driver, ScenarioName},
    import::gltf::import,
    params::Params,
    rig::detect::detect,
    solver::{tick, Character, Locomotion},
    wire::{
        decode_into, encode_entry, CharacterFrame, DecodedFrame, FrameWriter, Header, Layout,
        Quantized,
    },
};
use std::{hint::black_box, sync::Arc};

/// The robot's captured state at two successive ticks.
fn two_ticks() -> (Locomotion, CharacterFrame, CharacterFrame) {
    let model = import(&common::read_data("RobotExpressive.glb"), &mut |_| None).expect("import");
    let rig = detect(&model).expect("legs");
    let loco = Locomotion::analyse(Arc::new(model), rig, &Params::default()).expect("setup");
    let scale = eval::Scale::of(&loco).expect("scale");
    let run = eval::build(ScenarioName::Rough, &scale)
        .expect("scenario")
        .remove(0);
    let mut ch = Character::new(&loco).expect("character");
    let mut driver = Driver::new(&run.script, run.ground.as_ref(), run.up);
    let mut input = driver.input(eval::DT);
    let mut frames = Vec::new();
    for _ in 0..=90 {
        tick(&loco, &mut ch, &input, run.ground.as_ref());
        frames.push(CharacterFrame::capture(&ch));
        input = driver.step(eval::DT);
    }
    let now = frames.pop().unwrap();
    let before = frames.pop().unwrap();
    (loco, before, now)
}

fn bench(c: &mut Criterion) {
    let (loco, before, now) = two_ticks();
    let layout = Layout::new(&loco).expect("layout");
    let base = Quantized::from_frame(&before, &layout);
    let q = Quantized::from_frame(&now, &layout);
    eprintln!("wire: {} joints", layout.joints);

    let mut g = c.benchmark_group("wire");
    let mut scratch = Quantized::rest(&layout);
    g.bench_function("quantize", |b| {
        b.iter(|| {
            scratch.from_frame_into(black_box(&now), &layout);
            black_box(&scratch);
        })
    });
    let mut out = Vec::with_capacity(1024);
    for (name, baseline) in [("delta", Some(&base)), ("keyframe", None)] {
        g.bench_function(format!("encode/{name}"), |b| {
            b.iter(|| {
                out.clear();
                encode_entry(&mut out, 1000, 0, black_box(&q), &layout, baseline);
                black_box(out.len());
            })
        });
        let mut w = FrameWriter::new();
        w.begin(&Header {
            world: 1,
            tick: 90,
            server_time_us: 0,
            baseline: baseline.map(|_| 89),
        });
        w.character(1000, 0, &q, &layout, baseline).expect("entry");
        let bytes = w.finish().to_vec();
        eprintln!("wire/{name}: {} bytes a frame", bytes.len());
        let mut decoded = DecodedFrame::default();
        g.bench_function(format!("decode/{name}"), |b| {
            b.iter(|| {
                decode_into(
                    black_box(&bytes),
                    &|_| Some(&layout),
                    &|_, _| Some(&base),
                    &mut decoded,
                )
                .expect("decode");
                black_box(&decoded);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
