//! Sampling one clip and computing model-space transforms for a 50-joint
//! skeleton: the per-character cost every later stage starts from.
//!
//! `cargo bench -p footfall --bench sample`; divide by 50 for ns per joint.

use criterion::{criterion_group, criterion_main, Criterion};
use footfall::{
    Clip, Interpolation, Joint, ModelSpace, Property, Skeleton, Track, Transform, Wrap,
};
use glam::{Quat, Vec3};
use std::hint::black_box;

const JOINTS: usize = 50;

/// A chain-and-branches skeleton (parents at i/2, like a balanced rig)
/// with a 1 s, 30 fps rotation track on every joint and a root translation
/// track: what an imported walk cycle looks like.
fn fixture() -> (Skeleton, Clip) {
    let joints: Vec<Joint> = (0..JOINTS)
        .map(|i| Joint {
            name: format!("j{i}"),
            parent: (i > 0).then_some((i / 2) as u16),
            rest: Transform::from_translation_rotation(Vec3::new(0.0, 0.1, 0.02), Quat::IDENTITY),
        })
        .collect();
    let sk = Skeleton::new(joints).unwrap();
    let times: Vec<f32> = (0..=30).map(|k| k as f32 / 30.0).collect();
    let mut tracks = Vec::new();
    for j in 0..JOINTS {
        let values: Vec<f32> = times
            .iter()
            .flat_map(|&t| {
                Quat::from_euler(
                    glam::EulerRot::XYZ,
                    (t * std::f32::consts::TAU + j as f32).sin() * 0.5,
                    0.1,
                    0.2,
                )
                .to_array()
            })
            .collect();
        tracks.push(
            Track::new(
                j as u16,
                Property::Rotation,
                Interpolation::Linear,
                times.clone(),
                values,
            )
            .unwrap(),
        );
    }
    let root: Vec<f32> = times
        .iter()
        .flat_map(|&t| {
            [
                0.0,
                1.0 + 0.05 * (t * 2.0 * std::f32::consts::TAU).sin(),
                0.0,
            ]
        })
        .collect();
    tracks.push(
        Track::new(
            0,
            Property::Translation,
            Interpolation::Linear,
            times.clone(),
            root,
        )
        .unwrap(),
    );
    let clip = Clip::new("walk", tracks, &sk).unwrap();
    (sk, clip)
}

fn bench(c: &mut Criterion) {
    let (sk, clip) = fixture();
    let mut pose = sk.rest_pose();
    let mut ms = ModelSpace::new(&sk);
    let mut t = 0.0f32;
    let mut g = c.benchmark_group("50 joints");
    g.bench_function("sample", |b| {
        b.iter(|| {
            t += 0.0167;
            clip.sample(&sk, black_box(t), Wrap::Loop, &mut pose);
        })
    });
    g.bench_function("model_space", |b| {
        b.iter(|| ms.compute(&sk, black_box(&pose)))
    });
    g.bench_function("sample+model_space", |b| {
        b.iter(|| {
            t += 0.0167;
            clip.sample(&sk, black_box(t), Wrap::Loop, &mut pose);
            ms.compute(&sk, &pose);
            black_box(ms.matrices()[JOINTS - 1]);
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
