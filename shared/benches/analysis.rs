//! Analysing one walk cycle with two legs at 5 ms sampling (SPEC §2).
//!
//! `cargo bench -p footfall --bench analysis`. The biped's walk is 1.1 s
//! (220 samples); scale by 200/220 for the 1 s figure. The
//! sampling pass alone is measured beside it, so the share of the
//! analysis proper is visible in one run.

use criterion::{criterion_group, criterion_main, Criterion};
use footfall::{analysis, demo};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let d = demo::build("biped", &Default::default()).unwrap();
    let rig = d.truth_rig().unwrap();
    let clip = d.model.clip("walk").unwrap();
    let options = analysis::AnalysisOptions::default();
    let mut g = c.benchmark_group("biped walk, 2 legs, 5 ms");
    g.bench_function("sample markers", |b| {
        b.iter(|| analysis::sampling::sample(&d.model, black_box(clip), &rig, &options).unwrap())
    });
    g.bench_function("analyse", |b| {
        b.iter(|| analysis::analyse(&d.model, black_box(clip), &rig, &options).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
