//! `spinaxis serve [--db PATH] [--bind 127.0.0.1:8080] …`: opens or creates the SQLite
//! database, applies the migrations, loads the bundled SCD1/SCD2 data on first start,
//! and serves the API and `static/` until SIGINT or SIGTERM, then finishes in-flight
//! requests. Flags and their `SPINAXIS_*` variables: [`crate::config`].

use tokio::net::TcpListener;

use crate::api::{self, AppState};
pub use crate::config::ServeArgs;
use crate::config::{ConfigError, LogFormat, Settings};
use crate::store::StoreError;

/// How long a shutdown waits for the interrupted jobs to store their ends before the
/// database closes (they stop within a second of the interrupt).
const SHUTDOWN_JOBS_WAIT: std::time::Duration = std::time::Duration::from_secs(5);

/// Why the server could not start or stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// A setting is invalid.
    #[error("invalid setting: {0}")]
    Config(#[from] ConfigError),
    /// The database could not be opened, migrated or loaded.
    #[error("database {path}: {source}")]
    Store {
        /// The database file.
        path: String,
        /// What failed.
        source: StoreError,
    },
    /// The bundled data could not be read.
    #[error("bundled data: {0}")]
    Bundled(String),
    /// Binding or serving failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The IO error.
        source: std::io::Error,
    },
}

/// Installs the tracing subscriber (level from `RUST_LOG`, default `info`).
fn init_tracing(format: LogFormat) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,sqlx=warn"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_target(false);
    let _ = match format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
}

/// Resolves on SIGINT (Ctrl-C) or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = term => {},
    }
    tracing::info!("shutdown signal received; finishing in-flight requests");
}

/// Runs the server (blocking; builds its own tokio runtime).
pub fn run(args: &ServeArgs) -> Result<(), ServeError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|source| ServeError::Io {
            context: "starting the runtime".into(),
            source,
        })?;
    runtime.block_on(run_async(args.clone()))
}

/// Runs the server on the current tokio runtime until SIGINT/SIGTERM.
pub async fn run_async(args: ServeArgs) -> Result<(), ServeError> {
    let settings = Settings::from_args(args)?;
    init_tracing(settings.log_format);
    if !settings.static_dir.is_dir() {
        tracing::warn!(dir = %settings.static_dir.display(), "static dir not found; serving the API only");
    }
    let store = api::open_store(&settings).await.map_err(|e| match e {
        api::OpenError::Store(source) => ServeError::Store {
            path: settings.db.display().to_string(),
            source,
        },
        api::OpenError::Bundled(m) => ServeError::Bundled(m),
    })?;
    let listener = TcpListener::bind(settings.bind)
        .await
        .map_err(|source| ServeError::Io {
            context: format!("binding {}", settings.bind),
            source,
        })?;
    let addr = listener.local_addr().map_err(|source| ServeError::Io {
        context: "local address".into(),
        source,
    })?;
    tracing::info!(%addr, db = %settings.db.display(), "spinaxis serving");
    let jobs_settings = settings.jobs.clone();
    // Each of the slots of long computations gets its share of the cores.
    crate::model::set_filter_threads(
        jobs_settings.compute_threads_or(crate::api::simulations::MAX_CONCURRENT_SIMULATIONS),
    );
    let state = AppState::new(store.clone(), settings);
    let work_jobs = state.work_jobs.clone();
    // The scheduler's runs share the request paths' slots and stop at shutdown too.
    let scheduler_work = crate::work::Work::new();
    let scheduler = crate::jobs::service::spawn_scheduler(
        store.clone(),
        &jobs_settings,
        crate::jobs::schedule::SystemClock,
        shutdown_signal(),
        work_jobs.slots(),
        scheduler_work.clone(),
    );
    let app = api::app(state);
    let ending_jobs = work_jobs.clone();
    // A shutdown interrupts the long computations, so in-flight requests and a scheduled
    // nightly job end within a second; an interrupted nightly job runs again at the next
    // start (its recovery), an interrupted job of the runner reads `interrupted`.
    let shutdown = async move {
        shutdown_signal().await;
        work_jobs.interrupt_all();
        scheduler_work.interrupt();
    };
    let result = api::serve(listener, app, shutdown).await;
    // The interrupted jobs store their ends before the database closes.
    if !ending_jobs.wait_until_ended(SHUTDOWN_JOBS_WAIT).await {
        tracing::warn!(
            "jobs still running {} s after the shutdown: the next start marks them interrupted",
            SHUTDOWN_JOBS_WAIT.as_secs()
        );
    }
    if let Some(task) = scheduler {
        if result.is_ok() {
            let _ = task.await; // a nightly job in progress finishes before the database closes
        } else {
            task.abort();
        }
    }
    store.close().await;
    tracing::info!("stopped");
    result.map_err(|source| ServeError::Io {
        context: "serving".into(),
        source,
    })
}
