//! The viewer's per-frame work for a streamed crowd of 200 (natively; the
//! same code in the page's wasm is `window.footfallBench`, see
//! `tests/tests/viewer.rs`): decode one frame of 200 characters against
//! the previous tick, push into the interpolation tracks, advance the
//! render clock, sample every track, step our own predicted character,
//! pose everything into bone rows. `cargo bench -p footfall-viewer`.
//!
//! One iteration is one page frame of a recorded 60 Hz stream (recording
//! and setup untimed); when the recording runs out the replay is set up
//! again, so every timed frame is a steady-state delta frame.

use criterion::{criterion_group, criterion_main, Criterion};
use footfall_viewer::replay::{record, Recording, Replay};
use std::time::{Duration, Instant};

const CHARACTERS: usize = 200;
const TICKS: usize = 600;
const WARMUP: usize = 60;

struct Cursor<'a> {
    rec: &'a Recording,
    replay: Replay,
    next: usize,
}

impl<'a> Cursor<'a> {
    fn new(rec: &'a Recording) -> Self {
        let mut replay = Replay::new(&rec.welcome).expect("replay");
        for f in &rec.frames[..WARMUP] {
            replay.frame(f).expect("frame");
        }
        Self {
            rec,
            replay,
            next: WARMUP,
        }
    }
}

fn crowd(c: &mut Criterion) {
    let rec = record(CHARACTERS, TICKS, 7).expect("a recording");
    let mut cursor = Cursor::new(&rec);
    let mut g = c.benchmark_group("viewer");
    g.sample_size(30);
    g.bench_function("frame/200_characters", |b| {
        b.iter_custom(|iters| {
            let mut spent = Duration::ZERO;
            for _ in 0..iters {
                if cursor.next == cursor.rec.frames.len() {
                    cursor = Cursor::new(&rec);
                }
                let f = &cursor.rec.frames[cursor.next];
                let t0 = Instant::now();
                cursor.replay.frame(f).expect("frame");
                spent += t0.elapsed();
                cursor.next += 1;
            }
            spent
        })
    });
    g.finish();
}

criterion_group!(benches, crowd);
criterion_main!(benches);
