//! Embedding footfall in your own game loop with your own raycast.
//!
//! `cargo run -p footfall --example embed`
//!
//! Offline, once per asset: import (here the built-in biped), detect the
//! legs, analyse the clips, build the shared `Locomotion`. At run time,
//! every tick: tell the solver where your character is and how it moves,
//! give it your ground, and read back the pose.

use footfall::{
    analysis::{analyse_all, AnalysisOptions},
    demo,
    params::Params,
    rig::detect::detect,
    solver::{tick, Character, Input, Locomotion},
    terrain::{Aabb, Ground, Hit, Ray},
};
use glam::{Quat, Vec3};
use std::sync::Arc;

/// Your game's ground: here gentle waves, raycast by marching along the
/// ray and refining the crossing (a real game would call its physics).
struct Waves;

impl Waves {
    fn height(x: f32, z: f32) -> f32 {
        0.08 * (x * 0.7).sin() + 0.12 * (z * 0.35).sin()
    }
}

impl Ground for Waves {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        let ray = ray.normalized()?;
        let above = |t: f32| {
            let p = ray.at(t);
            p.y - Self::height(p.x, p.z)
        };
        let step = 0.02;
        let mut t = 0.0;
        while t < ray.max {
            let next = (t + step).min(ray.max);
            if above(t) >= 0.0 && above(next) < 0.0 {
                let (mut a, mut b) = (t, next);
                for _ in 0..30 {
                    let m = 0.5 * (a + b);
                    if above(m) >= 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                let p = ray.at(a);
                let e = 1e-3;
                let dx = (Self::height(p.x + e, p.z) - Self::height(p.x - e, p.z)) / (2.0 * e);
                let dz = (Self::height(p.x, p.z + e) - Self::height(p.x, p.z - e)) / (2.0 * e);
                return Some(Hit {
                    point: p,
                    normal: Vec3::new(-dx, 1.0, -dz).normalize(),
                    distance: a,
                });
            }
            t = next;
        }
        None
    }

    fn bounds(&self) -> Aabb {
        Aabb::new(Vec3::splat(-1e6), Vec3::splat(1e6))
    }
}

fn main() -> Result<(), footfall::Error> {
    // Offline.
    let model = demo::build("biped", &Default::default())?.model;
    let rig = detect(&model)?;
    let analyses = analyse_all(&model, &rig, &AnalysisOptions::default())?;
    for a in &analyses {
        println!(
            "clip {:<6} {:?}: {:.2} m/s",
            a.name, a.kind, a.native_speed_mps
        );
    }
    let loco = Locomotion::new(Arc::new(model), rig, analyses, &Params::default())?;

    // Run time: one character walking a circle on the waves at 60 Hz.
    let mut character = Character::new(&loco)?;
    let ground = Waves;
    let (speed, turn, dt) = (1.4f32, 0.25f32, 1.0 / 60.0);
    let (mut position, mut heading) = (Vec3::ZERO, 0.0f32);
    for frame in 0..600 {
        let orientation = Quat::from_rotation_y(heading);
        let velocity = orientation * Vec3::new(0.0, 0.0, speed);
        position.y = Waves::height(position.x, position.z);
        tick(
            &loco,
            &mut character,
            &Input {
                position,
                orientation,
                velocity,
                angular_speed: turn,
                dt,
            },
            &ground,
        );
        if frame % 60 == 0 {
            let feet: Vec<String> = character
                .legs
                .iter()
                .map(|l| {
                    format!(
                        "{:?} at ({:.2}, {:.2}, {:.2})",
                        l.phase, l.footprint.heel.x, l.footprint.heel.y, l.footprint.heel.z
                    )
                })
                .collect();
            println!("t = {:>4.1} s  {}", frame as f32 * dt, feet.join("  "));
        }
        position += velocity * dt;
        heading += turn * dt;
    }
    // `character.pose` (local transforms) and `character.model_space`
    // are what you skin your mesh with, placed at `root_position` /
    // `root_orientation`.
    Ok(())
}
