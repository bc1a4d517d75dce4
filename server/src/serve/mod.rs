//! `footfall serve`: the HTTP server. State lives in one place
//! ([`AppState`]), handlers are thin, errors render themselves
//! ([`error::ApiError`]).
//!
//! So far it answers clip analysis (`POST /api/v1/analyze`), keeps
//! uploaded models (`/api/v1/models`) and health checks; worlds, streaming and the viewer come with the rest of the
//! server issue.

mod analyze;
mod error;
mod models;

use axum::{extract::DefaultBodyLimit, routing::get, routing::post, Router};
use std::{net::SocketAddr, sync::Arc, time::Duration};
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
    pub data_dir: std::path::PathBuf,
}

/// Everything the handlers share.
#[derive(Clone)]
pub struct AppState {
    pub max_upload: usize,
    pub analyze_timeout: Duration,
    /// Permits for analyses in flight; a permit lives as long as the
    /// blocking analysis does, even past its time limit.
    pub analyses: Arc<Semaphore>,
    pub data_dir: std::path::PathBuf,
}

impl AppState {
    pub fn new(args: &Args) -> Self {
        Self {
            max_upload: usize::try_from(args.max_upload_mb.saturating_mul(1 << 20))
                .unwrap_or(usize::MAX),
            analyze_timeout: Duration::from_secs(args.analyze_timeout_s.max(1)),
            analyses: Arc::new(Semaphore::new(args.analyze_concurrency.max(1))),
            data_dir: args.data_dir.clone(),
        }
    }
}

/// The routes.
pub fn router(state: AppState) -> Router {
    Router::new()
        .route("/healthz", get(|| async { "ok" }))
        .route("/api/v1/analyze", post(analyze::analyze))
        .route("/api/v1/models", post(models::upload).get(models::list))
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
        let app = router(AppState::new(&args));
        axum::serve(listener, app)
            .with_graceful_shutdown(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await?;
        Ok(())
    })
}
