//! `POST /api/v1/analyze`: a glTF/GLB file in, the same JSON as
//! `footfall analyze --json` out.

use super::{error::ApiError, AppState};
use axum::{body::Body, extract::State, http::StatusCode, Json};
use footfall::{
    analysis::{self, report::Report, AnalysisOptions, ClipKind},
    import,
    rig::detect::detect,
};

pub async fn analyze(State(state): State<AppState>, body: Body) -> Result<Json<Report>, ApiError> {
    let bytes = read_upload(&state, body).await?;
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
        run(&bytes)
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

fn run(bytes: &[u8]) -> Result<Report, ApiError> {
    // Uploads are self-contained: external buffers and images are not
    // fetched.
    let model = import::gltf::import(bytes, &mut |_| None)?;
    let rig = detect(&model)?;
    let analyses = analysis::analyse_all(&model, &rig, &AnalysisOptions::default())?;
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
    Ok(Report::new(&model, &rig, &analyses))
}
