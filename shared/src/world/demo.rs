//! The demo world a first visitor sees: the built-in characters on the
//! demo terrain, some following paths over the stairs and the hill, some
//! wandering over rough ground and among the crates.

use super::{
    controller::facing, terrain::demo_features, Controller, Path, Steering, TerrainSpec, Wander,
    World,
};
use crate::{demo, eval::Scale, params::Params, rig::detect::detect, solver::Locomotion, Error};
use glam::Vec3;
use std::sync::Arc;

/// A built-in character as a user's model would be set up: legs detected
/// (not the generator's truth), every clip analysed, default parameters.
pub fn builtin(name: &str) -> Result<Locomotion, Error> {
    let model = demo::build(name, &Default::default())?.model;
    let rig = detect(&model)?;
    Locomotion::analyse(Arc::new(model), rig, &Params::default())
}

/// Steering at the character's slowest cycle's native speed.
fn steering(loco: &Locomotion) -> Result<Steering, Error> {
    Ok(Steering {
        speed: Scale::of(loco)?.walk_speed(),
        arrive: 0.6 * loco.leg_length,
    })
}

/// The demo world, populated, with `models` holding the built-ins by name
/// (so a caller can spawn more of them).
pub fn world(seed: u64) -> Result<(World, Vec<(String, usize)>), Error> {
    let mut world = World::new(TerrainSpec::Demo { seed })?;
    let mut slots = Vec::new();
    for &name in demo::NAMES {
        let slot = world.add_model(Arc::new(builtin(name)?));
        slots.push((name.to_owned(), slot));
    }
    let slot = |n: &str| slots.iter().find(|(m, _)| m == n).map(|s| s.1).unwrap_or(0);
    let (biped, quad, hexa) = (slot("biped"), slot("quadruped"), slot("hexapod"));
    let steer = |world: &World, s: usize| steering(&world.models()[s]);
    let f = demo_features();
    let xz = |x: f32, z: f32| Vec3::new(x, 0.0, z);

    // Up the stairs, down the far side, back along the floor beside them.
    let s = f.stairs;
    let stairs = vec![
        xz(s.x, s.z - 1.5),
        xz(s.x, s.z + f.stairs_length + 1.0),
        xz(s.x + 2.5, s.z + f.stairs_length + 1.0),
        xz(s.x + 2.5, s.z - 1.5),
    ];
    // Over the hill and back round its side.
    let h = f.hill;
    let hill = vec![
        xz(h.x - 1.0, h.z),
        xz(h.x + f.hill_length + 1.0, h.z),
        xz(h.x + f.hill_length + 1.0, h.z + 3.0),
        xz(h.x - 1.0, h.z + 3.0),
    ];
    let paths = [(biped, stairs), (quad, hill)];
    for (s, points) in paths {
        let heading = facing(points[0], points[1]);
        let c = Controller::Path(Path::new(points.clone(), steer(&world, s)?));
        world.spawn(s, points[0], heading, c)?;
    }
    let wanderers = [
        (biped, f.crates, f.crates_half, 1),
        (biped, xz(2.0, 3.0), 3.5, 2),
        (quad, f.rough, f.rough_half - 1.0, 3),
        (hexa, f.rough, f.rough_half - 1.0, 4),
        (hexa, xz(2.0, 3.0), 3.0, 5),
    ];
    for (s, centre, radius, k) in wanderers {
        let w = Wander::new(centre, radius, steer(&world, s)?, seed.wrapping_add(k));
        let start = w.target();
        let heading = facing(start, centre);
        world.spawn(s, start, heading, Controller::Wander(w))?;
    }
    Ok((world, slots))
}
