//! `footfall bake --model FILE.glb|BUILTIN [--rig RIG.json] --scenario NAME
//! [--seconds S] [--fps N] --out OUT.glb`: one `footfall eval` scenario,
//! solved, written as a GLB any glTF viewer plays (`footfall::bake`).

use crate::load;
use anyhow::Context;
use footfall::{bake, params::Params, solver::Locomotion};
use std::{path::PathBuf, sync::Arc};

#[derive(clap::Args)]
pub struct Args {
    /// The character: a .glb/.gltf/.bvh file or a built-in (biped, quadruped, hexapod).
    #[arg(long, value_name = "FILE.glb|BUILTIN")]
    pub model: String,
    /// Use this rig file instead of detecting the legs.
    #[arg(long, value_name = "RIG.json")]
    pub rig: Option<PathBuf>,
    /// The eval scenario to run (flat_native, stairs_up, planet, …).
    #[arg(long, value_name = "NAME")]
    pub scenario: String,
    /// Bake only the first S seconds (the whole scenario by default).
    // Hyphen values are let through so that "-2" reaches our check and its
    // message rather than clap's "unexpected argument".
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub seconds: Option<f64>,
    /// Frames per second of the animation (a whole number, 1 to 240).
    #[arg(long, value_name = "N", default_value_t = bake::DEFAULT_FPS as f64, allow_hyphen_values = true)]
    pub fps: f64,
    /// Where to write the GLB.
    #[arg(long, value_name = "OUT.glb")]
    pub out: PathBuf,
    /// Metres per BVH unit; detected from the legs' size when not given.
    #[arg(long)]
    pub bvh_scale: Option<f32>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // The request first: a typo in a name or a number fails at once,
    // before a model is loaded and analysed.
    let options = bake::Options::new(&args.scenario, args.fps, args.seconds)?;
    let model = load::model(&args.model, args.bvh_scale)?;
    let rig = load::rig(&model, args.rig.as_deref())?;
    let character = load::display_name(&args.model);
    let loco = Locomotion::analyse(Arc::new(model), rig, &Params::default())
        .with_context(|| format!("setting up '{character}'"))?;
    let baked = bake::bake(&loco, &options)
        .with_context(|| format!("{character}: baking scenario {}", options.scenario))?;
    std::fs::write(&args.out, &baked.glb)
        .with_context(|| format!("writing {}", args.out.display()))?;
    eprintln!(
        "wrote {} ({} bytes): {character} on {}, {} frames at {} fps ({:.3} s), \
         {} joints + root, {} terrain triangles",
        args.out.display(),
        baked.glb.len(),
        options.scenario,
        baked.frames,
        options.fps,
        baked.seconds,
        loco.model.skeleton.len(),
        baked.terrain_triangles,
    );
    Ok(())
}
