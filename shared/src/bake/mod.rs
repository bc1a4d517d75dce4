//! `footfall bake`: one `footfall eval` scenario, solved, as a glTF file
//! any viewer plays — for animators who work offline (a cutscene, a level
//! designer checking a staircase) and for checking the solver with other
//! tools.
//!
//! The file holds the character's skins and meshes under a root joint
//! that carries its world motion, one animation with every joint's solved
//! local rotation (and translation or scale where they move) at the frame
//! rate, and the scenario's ground as a mesh of its own in the same world
//! frame, drawn from [`Ground::tessellate`]
//! within [`TERRAIN_TOLERANCE`] of the surface the solver raycast, so feet
//! planted by the solver stand on what the file shows.
//!
//! In order: [`record`] runs the scenario as eval does (same runs, driver
//! and tick at 60 fps; see [`Options::tick`]), [`assemble`] builds the
//! [`Model`], [`export`] writes it. Pure and deterministic:
//! the same character and options give the same bytes, and no clock is
//! read.
//!
//! A scenario with several runs (`flat_native`, one per cycle) bakes them
//! one after another in the one animation, each from its start; their
//! grounds are the same plane, and the first run's is drawn.

mod assemble;
mod options;
mod record;

pub use assemble::{assemble, ROOT_NAME, RUN_CHANGE_SECONDS, TERRAIN_NAME};
pub use options::{Options, DEFAULT_FPS, MAX_FPS};
pub use record::{record, Frame, Recording, REGION_MARGIN};

use crate::{export, solver::Locomotion, terrain::Ground, Error, Model};

/// How far the drawn terrain may stray from the ground the solver
/// planted on, in leg lengths (0.45 mm at a 0.9 m leg): a tenth of eval's
/// penetration and float bars, so the baked feet meet those bars on the
/// drawn terrain whenever they meet them on the real one.
pub const TERRAIN_TOLERANCE: f32 = 5e-4;

/// A finished bake.
pub struct Baked {
    /// What the file holds (the importer reads it back as this, with the
    /// root joint first).
    pub model: Model,
    /// The GLB file.
    pub glb: Vec<u8>,
    /// Frames in the animation, and its length in seconds.
    pub frames: usize,
    pub seconds: f32,
    /// The whole scenario's length at this frame rate.
    pub scenario_seconds: f32,
    /// Triangles of the terrain mesh.
    pub terrain_triangles: usize,
}

/// Runs `options.scenario` for the character `loco` and bakes it.
pub fn bake(loco: &Locomotion, options: &Options) -> Result<Baked, Error> {
    let rec = record(loco, options)?;
    let ground: &dyn Ground = rec
        .runs
        .first()
        .map(|r| r.ground.as_ref())
        .ok_or_else(|| Error::invalid("the scenario has no runs"))?;
    let terrain = ground.tessellate(&rec.region, TERRAIN_TOLERANCE * loco.leg_length)?;
    let terrain_triangles = terrain.triangle_count();
    let (model, terrain_material) =
        assemble(&loco.model, &rec.frames, terrain, options.scenario.as_str())?;
    let glb = export::to_glb_with(
        &model,
        &export::Options {
            double_sided: vec![terrain_material],
        },
    )?;
    Ok(Baked {
        frames: rec.frames.len(),
        seconds: rec.frames.last().map_or(0.0, |f| f.time),
        scenario_seconds: rec.scenario_seconds,
        terrain_triangles,
        model,
        glb,
    })
}
