//! `POST /api/v1/models` and `GET /api/v1/models`: uploaded models are
//! kept in the data directory under the SHA-256 of their bytes (the same
//! file uploaded twice is one model, and a restart finds them all), next
//! to a small JSON record of what they hold. Built-in characters are
//! listed with them.

use super::{analyze::read_upload, error::ApiError, AppState};
use axum::{
    body::Body,
    extract::{Query, State},
    http::StatusCode,
    Json,
};
use footfall::{demo, import};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// What the list and an upload answer about one model.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ModelRecord {
    /// A built-in's name, or the upload's content hash (hex SHA-256).
    pub id: String,
    /// "builtin" or "upload".
    pub kind: String,
    /// A display name: the built-in's, or the `name` the uploader gave.
    pub name: String,
    pub joints: usize,
    pub clips: Vec<String>,
    /// Size of the stored file (0 for built-ins).
    pub bytes: usize,
}

#[derive(Deserialize)]
pub struct UploadQuery {
    name: Option<String>,
}

pub fn models_dir(data: &Path) -> PathBuf {
    data.join("models")
}

pub async fn upload(
    State(state): State<AppState>,
    Query(q): Query<UploadQuery>,
    body: Body,
) -> Result<(StatusCode, Json<ModelRecord>), ApiError> {
    let bytes = read_upload(&state, body).await?;
    let data = state.data_dir.clone();
    let name = q.name.unwrap_or_else(|| "model".into());
    tokio::task::spawn_blocking(move || store(&data, &bytes, &name))
        .await
        .map_err(|e| {
            ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                format!("storing the model failed: {e}"),
            )
        })?
        .map(|(created, r)| {
            let status = if created {
                StatusCode::CREATED
            } else {
                StatusCode::OK
            };
            (status, Json(r))
        })
}

/// Imports `bytes` (only a model that imports is kept), then writes the
/// file and its record unless they are there already. Returns whether it
/// was new.
fn store(data: &Path, bytes: &[u8], name: &str) -> Result<(bool, ModelRecord), ApiError> {
    let model = import::gltf::import(bytes, &mut |_| None)?;
    let id = hex(&Sha256::digest(bytes));
    let dir = models_dir(data);
    let glb = dir.join(format!("{id}.glb"));
    let meta = dir.join(format!("{id}.json"));
    if let Some(existing) = read_record(&meta) {
        if glb.exists() {
            return Ok((false, existing));
        }
    }
    let record = ModelRecord {
        id: id.clone(),
        kind: "upload".into(),
        name: clean_name(name),
        joints: model.skeleton.len(),
        clips: model.clips.iter().map(|c| c.name.clone()).collect(),
        bytes: bytes.len(),
    };
    let io = |e: std::io::Error| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "storage",
            format!("writing to the data directory {}: {e}", data.display()),
        )
    };
    std::fs::create_dir_all(&dir).map_err(io)?;
    // Write then rename: a crash never leaves half a model under its id.
    write_atomic(&glb, bytes).map_err(io)?;
    let json = serde_json::to_vec_pretty(&record).expect("a record serialises");
    write_atomic(&meta, &json).map_err(io)?;
    Ok((true, record))
}

fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

fn read_record(path: &Path) -> Option<ModelRecord> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

/// Printable, at most 100 characters.
fn clean_name(name: &str) -> String {
    let s: String = name.chars().filter(|c| !c.is_control()).take(100).collect();
    if s.trim().is_empty() {
        "model".into()
    } else {
        s
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

pub async fn list(State(state): State<AppState>) -> Result<Json<Vec<ModelRecord>>, ApiError> {
    let data = state.data_dir.clone();
    let records = tokio::task::spawn_blocking(move || {
        let mut out: Vec<ModelRecord> = demo::NAMES
            .iter()
            .filter_map(|&n| {
                let d = demo::build(n, &Default::default()).ok()?;
                Some(ModelRecord {
                    id: n.to_owned(),
                    kind: "builtin".into(),
                    name: n.to_owned(),
                    joints: d.model.skeleton.len(),
                    clips: d.model.clips.iter().map(|c| c.name.clone()).collect(),
                    bytes: 0,
                })
            })
            .collect();
        let mut uploads: Vec<ModelRecord> = std::fs::read_dir(models_dir(&data))
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .filter(|p| p.with_extension("glb").exists())
            .filter_map(|p| read_record(&p))
            .collect();
        uploads.sort_by(|a, b| a.id.cmp(&b.id));
        out.extend(uploads);
        out
    })
    .await
    .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "internal", e.to_string()))?;
    Ok(Json(records))
}

/// `GET /api/v1/models/{id}/glb`: the model's file — an upload as stored,
/// a built-in exported — for a viewer to draw.
pub async fn glb(
    State(state): State<AppState>,
    axum::extract::Path(id): axum::extract::Path<String>,
) -> Result<impl axum::response::IntoResponse, ApiError> {
    let data = state.data_dir.clone();
    let bytes = tokio::task::spawn_blocking(move || -> Result<Vec<u8>, ApiError> {
        if demo::NAMES.contains(&id.as_str()) {
            let model = demo::build(&id, &Default::default())?.model;
            return Ok(footfall::export::to_glb(&model)?);
        }
        let well_formed = id.len() == 64 && id.bytes().all(|b| b.is_ascii_hexdigit());
        let path = models_dir(&data).join(format!("{id}.glb"));
        match std::fs::read(&path) {
            Ok(b) if well_formed => Ok(b),
            _ => Err(ApiError::new(
                StatusCode::NOT_FOUND,
                "unknown_model",
                format!("no model '{id}' (GET /api/v1/models lists them)"),
            )),
        }
    })
    .await
    .map_err(ApiError::internal)??;
    Ok((
        [(axum::http::header::CONTENT_TYPE, "model/gltf-binary")],
        bytes,
    ))
}
