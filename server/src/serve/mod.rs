//! `footfall serve`: the HTTP server. State lives in one place
//! ([`AppState`]), handlers are thin, errors render themselves
//! ([`error::ApiError`]).
//!
//! Routes: clip analysis (`POST /api/v1/analyze`), uploaded models
//! (`/api/v1/models`), worlds and their characters (`/api/v1/worlds…`),
//! the pose stream (`/api/v1/worlds/{id}/stream`, a WebSocket), metrics,
//! the OpenAPI document, health, and the viewer's files at `/`.

mod analyze;
mod catalog;
pub mod config;
mod error;
mod models;
mod stream;
mod worlds;

use crate::sim::{HostedWorld, Metrics};
use axum::{
    extract::{DefaultBodyLimit, State},
    routing::{delete, get, post},
    Router,
};
use std::collections::BTreeMap;
use std::{
    net::SocketAddr,
    path::PathBuf,
    sync::{Arc, RwLock},
    time::Duration,
};
use tokio::sync::Semaphore;

/// Command-line options (each also from the environment: `FOOTFALL_ADDR`,
/// `FOOTFALL_MAX_UPLOAD_MB`, …).
#[derive(clap::Args, Clone, Debug)]
pub struct Args {
    /// Address to listen on (port 0 picks a free one; the chosen address is
    /// printed on the first line of stdout).
    #[arg(long, env = "FOOTFALL_ADDR", default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Largest accepted upload, megabytes.
    #[arg(long, env = "FOOTFALL_MAX_UPLOAD_MB", default_value_t = 64)]
    pub max_upload_mb: u64,
    /// Longest an analysis may take before the request fails, seconds.
    #[arg(long, env = "FOOTFALL_ANALYZE_TIMEOUT_S", default_value_t = 30)]
    pub analyze_timeout_s: u64,
    /// Analyses run at once (more are refused with 429 until one ends).
    #[arg(long, env = "FOOTFALL_ANALYZE_CONCURRENCY", default_value_t = 2)]
    pub analyze_concurrency: usize,
    /// Where uploaded models are kept (created when needed).
    #[arg(long, env = "FOOTFALL_DATA_DIR", default_value = "footfall-data")]
    pub data_dir: PathBuf,
    /// Simulation rate of every world, ticks per second.
    #[arg(long, env = "FOOTFALL_TICK_HZ", default_value_t = 60.0, value_parser = parse_hz)]
    pub tick_hz: f32,
    /// Start the demo world (world 1: the built-in characters on stairs,
    /// a hill, rough ground and crates).
    #[arg(long, env = "FOOTFALL_DEMO", default_value_t = true, action = clap::ArgAction::Set)]
    pub demo: bool,
    /// The viewer's files, served at `/` (the build output of `viewer/`).
    #[arg(long, env = "FOOTFALL_VIEWER_DIR", default_value = "viewer/dist")]
    pub viewer_dir: PathBuf,
    /// A JSON file with any of these options (`{"addr": "0.0.0.0:80",
    /// "tick_hz": 30, …}`, names as here with `_`); command-line flags and
    /// environment variables override it.
    #[arg(long, env = "FOOTFALL_CONFIG")]
    pub config: Option<PathBuf>,
}

fn parse_hz(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|e| format!("{e}"))?;
    if (1.0..=1000.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("the tick rate must be within 1..=1000 Hz, got {v}"))
    }
}

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    pub max_upload: usize,
    pub analyze_timeout: Duration,
    /// Permits for analyses in flight; a permit lives as long as the
    /// blocking analysis does, even past its time limit.
    pub analyses: Arc<Semaphore>,
    pub data_dir: PathBuf,
    pub viewer_dir: PathBuf,
    pub tick_hz: f32,
    pub worlds: Arc<RwLock<BTreeMap<u32, Arc<HostedWorld>>>>,
    pub catalog: Arc<catalog::Catalog>,
    pub metrics: Metrics,
}

impl AppState {
    pub fn new(args: &Args) -> Self {
        Self {
            tick_hz: args.tick_hz,
            worlds: Default::default(),
            catalog: Default::default(),
            metrics: Metrics::new(),
            max_upload: usize::try_from(args.max_upload_mb.saturating_mul(1 << 20))
                .unwrap_or(usize::MAX),
            analyze_timeout: Duration::from_secs(args.analyze_timeout_s.max(1)),
            analyses: Arc::new(Semaphore::new(args.analyze_concurrency.max(1))),
            data_dir: args.data_dir.clone(),
            viewer_dir: args.viewer_dir.clone(),
        }
    }
}

/// The routes.
pub fn router(state: AppState) -> Router {
    Router::new()
        .route("/healthz", get(|| async { "ok" }))
        .route("/api/v1/analyze", post(analyze::analyze))
        .route("/api/v1/models", post(models::upload).get(models::list))
        .route("/api/v1/models/{id}/glb", get(models::glb))
        .route("/api/v1/worlds", post(worlds::create).get(worlds::list))
        .route("/api/v1/worlds/{id}", get(worlds::get))
        .route("/api/v1/worlds/{id}/characters", post(worlds::spawn))
        .route(
            "/api/v1/worlds/{id}/characters/{cid}",
            delete(worlds::delete),
        )
        .route("/api/v1/worlds/{id}/stream", get(stream::stream))
        .route("/api/v1/openapi.json", get(openapi))
        .route("/metrics", get(metrics))
        .fallback_service(viewer(&state.viewer_dir))
        // Bodies are read with our own limit so that a too-large upload
        // gets the same JSON error as every other failure.
        .layer(DefaultBodyLimit::disable())
        .layer(tower_http::trace::TraceLayer::new_for_http())
        .with_state(state)
}

/// Runs the server until Ctrl-C.
pub fn run(args: Args) -> anyhow::Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "footfall=info,tower_http=info".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.addr).await?;
        let addr = listener.local_addr()?;
        // The first line of stdout is the address (tests and scripts read it).
        println!("footfall serving on http://{addr}");
        tracing::info!(%addr, "listening");
        let state = AppState::new(&args);
        if args.demo {
            start_demo(&state)?;
        }
        let app = router(state.clone());
        axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await?;
        for w in state
            .worlds
            .read()
            .map(|w| w.values().cloned().collect::<Vec<_>>())
            .unwrap_or_default()
        {
            w.stop();
        }
        Ok(())
    })
}

/// World 1: the demo world, its built-ins also in the catalogue so more
/// characters of them share the same setup.
fn start_demo(state: &AppState) -> anyhow::Result<()> {
    let (world, slots) = footfall::world::demo::world(0)?;
    let ids: Vec<String> = slots.iter().map(|(name, _)| name.clone()).collect();
    for (name, slot) in &slots {
        state.catalog.insert(name, world.models()[*slot].clone());
    }
    let hosted = HostedWorld::start(1, world, ids, state.tick_hz, state.metrics.clone())?;
    state
        .worlds
        .write()
        .map_err(|_| anyhow::anyhow!("world registry poisoned"))?
        .insert(1, hosted);
    Ok(())
}

async fn metrics(State(state): State<AppState>) -> impl axum::response::IntoResponse {
    (
        [(
            axum::http::header::CONTENT_TYPE,
            "application/openmetrics-text; version=1.0.0; charset=utf-8",
        )],
        state.metrics.render(),
    )
}

/// The API described as OpenAPI 3.1 (kept beside the router; a test
/// checks every route is in it).
pub const OPENAPI: &str = include_str!("openapi.json");

async fn openapi() -> impl axum::response::IntoResponse {
    (
        [(axum::http::header::CONTENT_TYPE, "application/json")],
        OPENAPI,
    )
}

/// The viewer's files; until they are built, a page that says how.
fn viewer(dir: &std::path::Path) -> tower_http::services::ServeDir<axum::routing::MethodRouter> {
    tower_http::services::ServeDir::new(dir).fallback(get(no_viewer))
}

async fn no_viewer() -> (axum::http::StatusCode, axum::response::Html<&'static str>) {
    (
        axum::http::StatusCode::NOT_FOUND,
        axum::response::Html(NO_VIEWER),
    )
}

const NO_VIEWER: &str = "<!doctype html><title>footfall</title><h1>footfall</h1>\
<p>The viewer's files are not here (build <code>viewer/</code>, or pass <code>--viewer-dir</code>).\
The API is running: <a href=\"/api/v1/worlds\">/api/v1/worlds</a>, \
<a href=\"/api/v1/models\">/api/v1/models</a>, <a href=\"/api/v1/openapi.json\">/api/v1/openapi.json</a>, \
<a href=\"/metrics\">/metrics</a>.</p>";

#[cfg(test)]
mod tests {
    /// Every path the router serves is in the OpenAPI document, and the
    /// document names no path the router lacks.
    #[test]
    fn openapi_lists_exactly_the_routes() {
        let doc: serde_json::Value = serde_json::from_str(super::OPENAPI).expect("valid JSON");
        let documented: std::collections::BTreeSet<String> = doc["paths"]
            .as_object()
            .expect("paths")
            .keys()
            .cloned()
            .collect();
        // The router's source, up to these tests.
        let source = include_str!("mod.rs");
        let source = &source[..source.find("#[cfg(test)]").expect("tests module")];
        let served: std::collections::BTreeSet<String> = source
            .split(".route(")
            .skip(1)
            .filter_map(|s| s.trim_start().strip_prefix('"')?.split('"').next())
            .filter(|p| p.starts_with('/'))
            .map(str::to_owned)
            .collect();
        assert!(served.len() >= 10, "{served:?}");
        assert_eq!(served, documented);
    }
}
