//! `POST /api/v1/analyze`: a glTF/GLB file in, the same JSON as
//! `footfall analyze --json` out. The body is the file itself, or
//! `multipart/form-data` with the file in a part named `model` and,
//! optionally, a rig file (`footfall analyze --write-rig`'s JSON) in a
//! part named `rig` — the same as `footfall analyze --rig`.

use super::{error::ApiError, AppState};
use axum::{
    body::{Body, Bytes},
    extract::{FromRequest, Multipart, Request, State},
    http::{header::CONTENT_TYPE, StatusCode},
    Json,
};
use footfall::{
    analysis::{self, report::Report, AnalysisOptions, ClipKind},
    import,
    rig::{detect::detect, RigFile},
};

/// The largest rig file accepted in a multipart upload.
const MAX_RIG_BYTES: usize = 1 << 20;

pub async fn analyze(
    State(state): State<AppState>,
    req: Request,
) -> Result<Json<Report>, ApiError> {
    let multipart = req
        .headers()
        .get(CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("multipart/form-data"));
    let (bytes, rig) = if multipart {
        read_multipart(&state, req).await?
    } else {
        (read_upload(&state, req.into_body()).await?, None)
    };
    let permit = state.analyses.clone().try_acquire_owned().map_err(|_| {
        ApiError::new(
            StatusCode::TOO_MANY_REQUESTS,
            "busy",
            "too many analyses running; try again shortly",
        )
    })?;
    // Analysis is CPU work: off the async threads, holding its permit for
    // as long as it really runs.
    let job = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        run(&bytes, rig.as_deref())
    });
    match tokio::time::timeout(state.analyze_timeout, job).await {
        Ok(Ok(result)) => result.map(Json),
        Ok(Err(e)) => Err(ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal",
            format!("the analysis failed: {e}"),
        )),
        Err(_) => Err(ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            "timeout",
            format!(
                "the analysis took longer than {} s",
                state.analyze_timeout.as_secs()
            ),
        )),
    }
}

/// Reads an uploaded model: no more than the upload limit (413 beyond),
/// and it must look like glTF (415 otherwise).
pub async fn read_upload(state: &AppState, body: Body) -> Result<axum::body::Bytes, ApiError> {
    let bytes = axum::body::to_bytes(body, state.max_upload)
        .await
        .map_err(|e| {
            ApiError::new(
                StatusCode::PAYLOAD_TOO_LARGE,
                "payload_too_large",
                format!(
                    "the upload is larger than {} bytes (or was cut off: {e})",
                    state.max_upload
                ),
            )
        })?;
    if !looks_like_gltf(&bytes) {
        return Err(ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
            "expected a GLB file (magic \"glTF\") or glTF JSON",
        ));
    }
    Ok(bytes)
}

/// GLB starts with its magic; glTF JSON with an object.
fn looks_like_gltf(bytes: &[u8]) -> bool {
    bytes.starts_with(b"glTF")
        || bytes
            .iter()
            .find(|b| !b.is_ascii_whitespace())
            .is_some_and(|&b| b == b'{')
}

/// A multipart upload: the `model` part (required, within the upload
/// limit, glTF) and the `rig` part (optional JSON text).
async fn read_multipart(
    state: &AppState,
    req: Request,
) -> Result<(Bytes, Option<String>), ApiError> {
    let bad = |m: String| ApiError::new(StatusCode::BAD_REQUEST, "bad_multipart", m);
    let mut form = Multipart::from_request(req, state)
        .await
        .map_err(|e| bad(e.body_text()))?;
    let (mut model, mut rig) = (None, None);
    while let Some(mut field) = form
        .next_field()
        .await
        .map_err(|e| bad(format!("reading the form: {e}")))?
    {
        let name = field.name().unwrap_or_default().to_owned();
        let cap = match name.as_str() {
            "model" => state.max_upload,
            "rig" => MAX_RIG_BYTES,
            other => {
                return Err(bad(format!(
                    "unknown form part '{other}': expected 'model' and optionally 'rig'"
                )))
            }
        };
        let mut data = Vec::new();
        while let Some(chunk) = field
            .chunk()
            .await
            .map_err(|e| bad(format!("reading part '{name}': {e}")))?
        {
            if data.len() + chunk.len() > cap {
                return Err(ApiError::new(
                    StatusCode::PAYLOAD_TOO_LARGE,
                    "payload_too_large",
                    format!("form part '{name}' is larger than {cap} bytes"),
                ));
            }
            data.extend_from_slice(&chunk);
        }
        if name == "model" {
            model = Some(Bytes::from(data));
        } else {
            rig = Some(
                String::from_utf8(data)
                    .map_err(|_| bad("the rig part must be UTF-8 JSON".into()))?,
            );
        }
    }
    let model = model.ok_or_else(|| bad("the form has no 'model' part".into()))?;
    if !looks_like_gltf(&model) {
        return Err(ApiError::new(
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "unsupported_media_type",
            "the 'model' part must be a GLB file (magic \"glTF\") or glTF JSON",
        ));
    }
    Ok((model, rig))
}

fn run(bytes: &[u8], rig_json: Option<&str>) -> Result<Report, ApiError> {
    // Uploads are self-contained: external buffers and images are not
    // fetched.
    let mut model = import::gltf::import(bytes, &mut |_| None)?;
    let rig = match rig_json {
        Some(text) => RigFile::from_json(text)
            .and_then(|f| f.resolve(&model))
            .map_err(|e| {
                ApiError::new(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "bad_rig",
                    format!("the rig file does not fit the model: {e}"),
                )
            })?,
        None => detect(&model)?,
    };
    let analyses = analysis::analyse_model(&mut model, &rig, &AnalysisOptions::default())?;
    if !analyses.iter().any(|a| a.kind == ClipKind::Cycle) {
        let reasons: Vec<String> = analyses
            .iter()
            .map(|a| match &a.reason {
                Some(r) => format!("'{}': {r}", a.name),
                None => format!("'{}': {:?}", a.name, a.kind),
            })
            .collect();
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "no_cycles",
            format!(
                "no walk or run cycle among the clips ({})",
                reasons.join("; ")
            ),
        ));
    }
    let units = footfall::units::for_gltf(&model, &rig)?;
    Ok(Report::new(&model, &rig, &analyses, &units)?)
}
