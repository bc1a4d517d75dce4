//! Loading a model named on the command line: a file by its extension, or
//! a built-in demo character by name.

use anyhow::{bail, Context};
use footfall::{
    demo, import,
    rig::{detect::detect, RigFile},
    units::{self, Units},
    Model, Rig,
};
use std::path::Path;

pub fn model(spec: &str, bvh_scale: Option<f32>) -> anyhow::Result<Model> {
    Ok(model_with_units(spec, bvh_scale)?.0)
}

/// The model and, for BVH (which the importer scales to metres), the unit
/// it was read in; `bvh_scale` (`--bvh-scale`) overrides detection.
pub fn model_with_units(
    spec: &str,
    bvh_scale: Option<f32>,
) -> anyhow::Result<(Model, Option<Units>)> {
    let path = Path::new(spec);
    if !path.exists() {
        if demo::NAMES.contains(&spec) {
            return Ok((demo::build(spec, &Default::default())?.model, None));
        }
        bail!(
            "'{spec}' is neither a file nor a built-in character ({})",
            demo::NAMES.join(", ")
        );
    }
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let model = match ext.as_str() {
        "bvh" => {
            let clip_name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("motion");
            let (model, units) = units::import_bvh(&bytes, clip_name, bvh_scale)
                .with_context(|| format!("importing {}", path.display()))?;
            return Ok((model, Some(units)));
        }
        "glb" | "gltf" => {
            let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
            // External buffers and images load relative to the file, and
            // never from outside its folder.
            import::gltf::import(&bytes, &mut |uri| {
                let rel = Path::new(uri);
                if rel.is_absolute()
                    || rel
                        .components()
                        .any(|c| matches!(c, std::path::Component::ParentDir))
                {
                    return None;
                }
                std::fs::read(dir.join(rel)).ok()
            })
        }
        other => bail!("unknown file type '.{other}': expected .glb, .gltf or .bvh"),
    };
    Ok((
        model.with_context(|| format!("importing {}", path.display()))?,
        None,
    ))
}

/// The unit a model's lengths are in: what the BVH import found, or the
/// glTF rule on the legs `rig` found.
pub fn units(model: &Model, rig: &Rig, bvh: Option<Units>) -> anyhow::Result<Units> {
    match bvh {
        Some(u) => Ok(u),
        None => units::for_gltf(model, rig).context("measuring the legs for the units"),
    }
}

/// The legs of `model`: from a rig file when given, detected otherwise.
pub fn rig(model: &Model, file: Option<&Path>) -> anyhow::Result<Rig> {
    match file {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            RigFile::from_json(&text)
                .and_then(|f| f.resolve(model))
                .with_context(|| format!("rig file {}", path.display()))
        }
        None => {
            detect(model).context("detecting the legs (pass --rig RIG.json to set them by hand)")
        }
    }
}

/// How a model named on the command line is called in output: a built-in
/// by its name, a file by its stem.
pub fn display_name(spec: &str) -> String {
    let path = Path::new(spec);
    if !path.exists() && demo::NAMES.contains(&spec) {
        return spec.to_owned();
    }
    path.file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(spec)
        .to_owned()
}
