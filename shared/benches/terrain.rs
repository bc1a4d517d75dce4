//! Raycasts per second for each ground (SPEC §4: every footprint is
//! grounded with raycasts, several per leg per frame).
//!
//! `cargo bench -p footfall --bench terrain`. Each iteration casts a batch
//! of 1,024 precomputed rays (seeded, so every run casts the same ones):
//! downward footprint probes from 0.5–2.5 m above random points of the
//! area, tilted up to ~17°. Rays/s = 1,024 / time per iteration. The BVH
//! mesh (~50k triangles, a rough heightfield triangulated) is measured
//! beside a brute-force loop over the same triangles, so their ratio comes
//! from the same run.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use footfall::terrain::{shapes, Ground, Heightfield, Plane, Ray};
use glam::Vec3;
use std::hint::black_box;

const BATCH: usize = 1024;

fn rays(half: f32, seed: u64) -> Vec<Ray> {
    let mut s = seed;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..BATCH)
        .map(|_| {
            let x = (next() * 2.0 - 1.0) * half;
            let z = (next() * 2.0 - 1.0) * half;
            let y = 0.5 + 2.0 * next();
            let dir = Vec3::new(next() - 0.5, -1.7, next() - 0.5).normalize();
            Ray::new(Vec3::new(x, y + 1.0, z), dir, 10.0)
        })
        .collect()
}

fn cast_all(g: &dyn Ground, rays: &[Ray]) -> usize {
    rays.iter()
        .filter(|r| g.raycast(black_box(r)).is_some())
        .count()
}

fn bench(c: &mut Criterion) {
    let plane = Plane::horizontal(0.0).unwrap();
    let hf = Heightfield::rough(1, 256, 0.1, 0.5).unwrap();
    let hf_mesh = Heightfield::rough(2, 160, 0.1, 0.5)
        .unwrap()
        .to_mesh()
        .unwrap();
    let sphere = shapes::sphere(Vec3::new(0.0, -50.0, 0.0), 50.0).unwrap();
    let r_hf = rays(12.0, 0x1234_5678);
    let r_mesh = rays(7.5, 0x8765_4321);

    let mut g = c.benchmark_group("raycast x1024");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("plane", |b| b.iter(|| cast_all(&plane, &r_hf)));
    g.bench_function("heightfield 256x256", |b| b.iter(|| cast_all(&hf, &r_hf)));
    g.bench_function(format!("mesh BVH {} triangles", hf_mesh.len()), |b| {
        b.iter(|| cast_all(&hf_mesh, &r_mesh))
    });
    g.bench_function(
        format!("mesh brute force {} triangles", hf_mesh.len()),
        |b| {
            b.iter(|| {
                r_mesh
                    .iter()
                    .filter(|r| hf_mesh.raycast_brute(black_box(r)).is_some())
                    .count()
            })
        },
    );
    g.bench_function("sphere r=50", |b| b.iter(|| cast_all(&sphere, &r_hf)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
