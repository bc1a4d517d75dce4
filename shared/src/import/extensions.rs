//! glTF extensions: the compressed and web-optimised forms a file may take,
//! turned back into plain glTF before anything else reads it, and what to
//! do with a required extension we do not know.
//!
//! Known and handled: Draco and meshopt compression (decoded here),
//! `KHR_mesh_quantization` (the accessor reader takes every component
//! type), `KHR_texture_transform` (applied to the UVs as they are read),
//! WebP and KTX2 textures (their image becomes the texture's source; see
//! [`crate::image`] for decoding them). An unknown required extension is
//! refused in one sentence naming it, unless it is only used by meshes or
//! textures: then those are left out and the import says so in a warning,
//! since analysis needs only the skeleton and the clips.

use super::{decoded::Decoded, draco, meshopt};
use crate::Error;
use gltf::json;
use serde_json::Value;
use std::borrow::Cow;

pub const WEBP: &str = "EXT_texture_webp";
pub const BASISU: &str = "KHR_texture_basisu";

/// Extensions whose meaning the importer reproduces.
pub const HANDLED: [&str; 7] = [
    draco::NAME,
    meshopt::NAMES[0],
    meshopt::NAMES[1],
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    WEBP,
    BASISU,
];

/// Decompresses the file in place (new decoded buffers are appended to
/// `buffers`) and settles its required extensions; returns the warnings.
pub fn decompress(
    json: &mut json::Root,
    buffers: &mut Vec<Cow<'_, [u8]>>,
) -> Result<Vec<String>, Error> {
    let mut views = Decoded::new(json, 0);
    meshopt::decode_views(json, buffers, &mut views)?;
    let used = views.finish(json, buffers);
    let mut prims = Decoded::new(json, used);
    draco::decode_primitives(json, buffers, &mut prims)?;
    prims.finish(json, buffers);
    texture_sources(json)?;
    let warnings = unknown_required(json)?;
    json.extensions_required
        .retain(|e| !HANDLED.contains(&e.as_str()));
    Ok(warnings)
}

/// A WebP or KTX2 texture names its image in its extension, not in
/// `source`: make that image the source.
fn texture_sources(json: &mut json::Root) -> Result<(), Error> {
    let images = json.images.len();
    for (i, texture) in json.textures.iter_mut().enumerate() {
        let Some(others) = texture.extensions.as_mut().map(|e| &mut e.others) else {
            continue;
        };
        for name in [WEBP, BASISU] {
            let Some(ext) = others.remove(name) else {
                continue;
            };
            match ext.get("source").and_then(Value::as_u64) {
                Some(s) if (s as usize) < images => texture.source = json::Index::new(s as u32),
                _ => {
                    return Err(Error::GltfFormat(format!(
                        "texture {i}: {name} names no image among the file's {images}"
                    )))
                }
            }
        }
    }
    Ok(())
}

/// What an unknown required extension is used by, when that is only what
/// the analysis can do without.
#[derive(Clone, Copy, Default, Debug)]
struct Reach {
    meshes: bool,
    textures: bool,
}

/// Leaves out the meshes or textures an unknown required extension is
/// needed for (with a warning each), or refuses the file when the
/// skeleton or clips would need it.
fn unknown_required(json: &mut json::Root) -> Result<Vec<String>, Error> {
    let unknown: Vec<String> = json
        .extensions_required
        .iter()
        .filter(|e| !HANDLED.contains(&e.as_str()))
        .cloned()
        .collect();
    if unknown.is_empty() {
        return Ok(Vec::new());
    }
    let root = serde_json::to_value(&*json).map_err(|e| Error::GltfFormat(e.to_string()))?;
    let mut warnings = Vec::new();
    for name in unknown {
        let reach = reach(&root, &name).ok_or_else(|| Error::UnsupportedExtension(name.clone()))?;
        if reach.meshes {
            json.nodes.iter_mut().for_each(|n| n.mesh = None);
            warnings.push(format!(
                "the meshes need the glTF extension {name}, which Footfall does not \
                 support: they are left out, and the legs are found from the joints alone"
            ));
        }
        if reach.textures {
            drop_textures(json);
            warnings.push(format!(
                "the textures need the glTF extension {name}, which Footfall does not \
                 support: the model is drawn untextured"
            ));
        }
        json.extensions_required.retain(|e| *e != name);
    }
    Ok(warnings)
}

/// Which parts of the file use extension `name`; `None` when the skeleton,
/// clips or data would need it, or it is used nowhere we can see (then we
/// cannot know what it changes).
fn reach(root: &Value, name: &str) -> Option<Reach> {
    let mut reach = Reach::default();
    for (key, section) in root.as_object()? {
        if matches!(key.as_str(), "extensionsUsed" | "extensionsRequired") || !uses(section, name) {
            continue;
        }
        match key.as_str() {
            "meshes" => reach.meshes = true,
            "textures" | "images" | "samplers" | "materials" => reach.textures = true,
            _ => return None,
        }
    }
    (reach.meshes || reach.textures).then_some(reach)
}

/// Whether any `extensions` object within `v` has `name`.
fn uses(v: &Value, name: &str) -> bool {
    match v {
        Value::Object(o) => {
            o.get("extensions")
                .and_then(Value::as_object)
                .is_some_and(|e| e.contains_key(name))
                || o.values().any(|x| uses(x, name))
        }
        Value::Array(a) => a.iter().any(|x| uses(x, name)),
        _ => false,
    }
}

/// Every texture reference of every material removed, and the textures
/// and images with them.
fn drop_textures(json: &mut json::Root) {
    for m in &mut json.materials {
        m.pbr_metallic_roughness.base_color_texture = None;
        m.pbr_metallic_roughness.metallic_roughness_texture = None;
        m.normal_texture = None;
        m.occlusion_texture = None;
        m.emissive_texture = None;
    }
    json.textures.clear();
    json.images.clear();
}
