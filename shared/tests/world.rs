//! Worlds: the demo world runs, its controllers do what they say, and two
//! worlds from the same start with the same inputs stay identical (what
//! client prediction relies on).

use footfall::world::{self, Controller, PlayerInput, TerrainSpec, World};
use glam::{Quat, Vec3};
use std::sync::Arc;

const DT: f32 = 1.0 / 60.0;

fn poses(w: &World) -> Vec<u32> {
    w.agents()
        .iter()
        .flat_map(|a| {
            let mut bits: Vec<u32> = a
                .character
                .pose
                .locals()
                .iter()
                .flat_map(|t| {
                    t.rotation
                        .to_array()
                        .into_iter()
                        .chain(t.translation.to_array())
                })
                .map(f32::to_bits)
                .collect();
            bits.extend(a.character.root_position.to_array().map(f32::to_bits));
            bits
        })
        .collect()
}

#[test]
fn demo_world_is_deterministic() {
    let (mut a, _) = world::demo::world(7).unwrap();
    let (mut b, _) = world::demo::world(7).unwrap();
    for _ in 0..240 {
        a.step(DT);
        b.step(DT);
    }
    assert_eq!(a.tick(), 240);
    assert_eq!(poses(&a), poses(&b));
    // A different seed is a different walk.
    let (mut c, _) = world::demo::world(8).unwrap();
    for _ in 0..240 {
        c.step(DT);
    }
    assert_ne!(poses(&a), poses(&c));
}

#[test]
fn demo_characters_walk_their_routes() {
    let (mut w, _) = world::demo::world(1).unwrap();
    assert!(w.agents().len() >= 6);
    let start: Vec<Vec3> = w.agents().iter().map(|a| a.mover.position).collect();
    let mut travelled = vec![0.0f32; start.len()];
    let mut last = start.clone();
    for _ in 0..(30.0 / DT) as usize {
        w.step(DT);
        for (i, a) in w.agents().iter().enumerate() {
            let p = a.mover.position;
            assert!(p.is_finite() && a.character.root_position.is_finite());
            assert!(a
                .character
                .pose
                .locals()
                .iter()
                .all(|t| t.rotation.is_finite() && t.translation.is_finite()));
            travelled[i] += (p - last[i]).length();
            last[i] = p;
            if let Controller::Wander(wd) = &a.controller {
                let off = p - wd.centre;
                let flat = Vec3::new(off.x, 0.0, off.z).length();
                assert!(
                    flat < wd.radius + 2.0 * a.mover.leg + 1.0,
                    "agent {} wandered {flat} from its centre (radius {})",
                    a.id,
                    wd.radius
                );
            }
        }
    }
    for (i, a) in w.agents().iter().enumerate() {
        // 30 s at walking pace, pauses included: well over 5 m each.
        assert!(
            travelled[i] > 5.0,
            "agent {} walked only {}",
            a.id,
            travelled[i]
        );
        if let Controller::Path(p) = &a.controller {
            // Round at least past the first corners.
            assert!(p.next_waypoint() != 1 || travelled[i] > 20.0);
        }
    }
}

#[test]
fn the_stairs_walker_climbs_and_the_hill_walker_too() {
    let (mut w, _) = world::demo::world(1).unwrap();
    let mut top = [0.0f32; 2];
    for _ in 0..(40.0 / DT) as usize {
        w.step(DT);
        for (k, a) in w.agents().iter().take(2).enumerate() {
            top[k] = top[k].max(a.mover.position.y);
        }
    }
    // Six 0.15 m steps; a 12° hill 4 m long (0.85 m high).
    assert!(top[0] > 0.8, "stairs walker peaked at {}", top[0]);
    assert!(top[1] > 0.7, "hill walker peaked at {}", top[1]);
}

#[test]
fn a_player_moves_by_its_input_and_only_a_player_takes_input() {
    let mut w = World::new(TerrainSpec::Flat).unwrap();
    let slot = w.add_model(Arc::new(world::demo::builtin("biped").unwrap()));
    let id = w
        .spawn(slot, Vec3::ZERO, Quat::IDENTITY, Controller::player())
        .unwrap();
    for _ in 0..60 {
        w.step(DT);
    }
    assert!(
        w.agent(id).unwrap().mover.position.length() < 1e-4,
        "stands still without input"
    );
    w.set_input(
        id,
        PlayerInput {
            velocity: Vec3::new(0.0, 0.0, 1.2),
            turn: 0.0,
        },
    )
    .unwrap();
    for _ in 0..120 {
        w.step(DT);
    }
    let p = w.agent(id).unwrap().mover.position;
    assert!(p.z > 1.5 && p.x.abs() < 1e-3, "{p}");
    // Hostile input: NaN is dropped, absurd speed clamped.
    w.set_input(
        id,
        PlayerInput {
            velocity: Vec3::new(f32::NAN, 0.0, 1.0),
            turn: f32::INFINITY,
        },
    )
    .unwrap();
    w.step(DT);
    assert!(w.agent(id).unwrap().character.root_position.is_finite());
    w.set_input(
        id,
        PlayerInput {
            velocity: Vec3::new(0.0, 0.0, 1e9),
            turn: 0.0,
        },
    )
    .unwrap();
    for _ in 0..600 {
        w.step(DT);
    }
    let a = w.agent(id).unwrap();
    let leg = a.mover.leg;
    assert!(
        a.mover.local_velocity.length()
            <= footfall::world::controller::MAX_PLAYER_SPEED * leg + 1e-3
    );
    // A wanderer refuses player input; an unknown id is an error.
    let (mut demo, _) = world::demo::world(0).unwrap();
    let wid = demo.agents()[3].id;
    assert!(demo.set_input(wid, PlayerInput::default()).is_err());
    assert!(demo.set_input(9999, PlayerInput::default()).is_err());
    assert!(demo.remove(wid));
    assert!(!demo.remove(wid));
    assert!(demo.agent(wid).is_none());
}

#[test]
fn terrain_specs_build_and_bad_ones_are_refused() {
    let json = r#"{"kind": "heightfield", "columns": 3, "rows": 2, "cell": 1.0, "heights": [0,0,0,1,1,1]}"#;
    let spec: TerrainSpec = serde_json::from_str(json).unwrap();
    let (g, _) = spec.build().unwrap();
    let hit = g
        .raycast(&footfall::terrain::Ray::new(
            Vec3::new(1.0, 5.0, 0.5),
            -Vec3::Y,
            10.0,
        ))
        .unwrap();
    assert!((hit.point.y - 0.5).abs() < 1e-5, "{:?}", hit.point);
    let bad = r#"{"kind": "heightfield", "columns": 3, "rows": 2, "cell": 1.0, "heights": [0]}"#;
    let spec: TerrainSpec = serde_json::from_str(bad).unwrap();
    assert!(spec
        .build()
        .err()
        .unwrap()
        .to_string()
        .contains("needs 6 heights"));
    let huge =
        r#"{"kind": "heightfield", "columns": 100000, "rows": 100000, "cell": 1.0, "heights": []}"#;
    let spec: TerrainSpec = serde_json::from_str(huge).unwrap();
    assert!(spec.build().is_err());
    assert!(serde_json::from_str::<TerrainSpec>(r#"{"kind": "lava"}"#).is_err());
    assert!(TerrainSpec::Planet { radius: f32::NAN }.build().is_err());
    let (planet, up) = TerrainSpec::Planet { radius: 20.0 }.build().unwrap();
    assert!(planet
        .raycast(&footfall::terrain::Ray::new(Vec3::Y, -Vec3::Y, 2.0))
        .is_some());
    assert!((up.at(Vec3::new(0.0, -20.0, 20.0)) - Vec3::Z).length() < 1e-5);
}
