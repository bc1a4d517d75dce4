//! Models characters can be spawned from, by id: the built-ins by name,
//! uploads by their content hash (`POST /api/v1/models`). A model is
//! imported, its legs detected and its clips analysed once, the first
//! time a character of it is spawned, off the async threads; the result
//! is shared by every world.

use super::{error::ApiError, models::models_dir};
use axum::http::StatusCode;
use footfall::{params::Params, rig::detect::detect, solver::Locomotion, world::demo::builtin};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

#[derive(Default)]
pub struct Catalog {
    ready: Mutex<HashMap<String, Arc<Locomotion>>>,
}

impl Catalog {
    /// Registers an already built model under `id` (the demo world's).
    pub fn insert(&self, id: &str, loco: Arc<Locomotion>) {
        if let Ok(mut m) = self.ready.lock() {
            m.insert(id.to_owned(), loco);
        }
    }

    /// The model `id`, set up on first use. Blocking: call it from
    /// `spawn_blocking`.
    pub fn get(&self, id: &str, data_dir: &Path) -> Result<Arc<Locomotion>, ApiError> {
        if let Some(l) = self.ready.lock().ok().and_then(|m| m.get(id).cloned()) {
            return Ok(l);
        }
        let loco = Arc::new(load(id, data_dir)?);
        if let Ok(mut m) = self.ready.lock() {
            // Two first requests may both build it; keep the first.
            return Ok(m.entry(id.to_owned()).or_insert(loco).clone());
        }
        Ok(loco)
    }
}

fn load(id: &str, data_dir: &Path) -> Result<Locomotion, ApiError> {
    if footfall::demo::NAMES.contains(&id) {
        return Ok(builtin(id)?);
    }
    let path = upload_path(id, data_dir).ok_or_else(|| unknown(id))?;
    let bytes = std::fs::read(&path).map_err(|_| unknown(id))?;
    let model = footfall::import::gltf::import(&bytes, &mut |_| None)?;
    let rig = detect(&model)?;
    Ok(Locomotion::analyse(
        Arc::new(model),
        rig,
        &Params::default(),
    )?)
}

/// The stored file of upload `id`, if `id` is a well-formed content hash
/// (so it can never name a path outside the data directory).
fn upload_path(id: &str, data_dir: &Path) -> Option<PathBuf> {
    let ok = id.len() == 64 && id.bytes().all(|b| b.is_ascii_hexdigit());
    let p = models_dir(data_dir).join(format!("{id}.glb"));
    (ok && p.exists()).then_some(p)
}

fn unknown(id: &str) -> ApiError {
    ApiError::new(
        StatusCode::NOT_FOUND,
        "unknown_model",
        format!(
            "no model '{id}': use a built-in ({}) or the id of an upload (GET /api/v1/models)",
            footfall::demo::NAMES.join(", ")
        ),
    )
}
