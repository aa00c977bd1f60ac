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

/// Installs the tracing subscriber (level from `RUST_LOG`, default `info`) on standard
/// output, coloured only when that is a terminal (a file or the journal gets plain text),
/// and a panic hook that logs a panic's message and location through it (so that
/// `--log-format json` stays one JSON object per line).
fn init_tracing(format: LogFormat) {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,sqlx=warn"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_target(false)
        .with_ansi(std::io::stdout().is_terminal());
    let installed = match format {
        LogFormat::Text => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
    if installed.is_ok() {
        std::panic::set_hook(Box::new(|info| {
            let message = info.payload_as_str().unwrap_or("(no message)");
            let location = info
                .location()
                .map(|l| format!("{}:{}:{}", l.file(), l.line(), l.column()))
                .unwrap_or_else(|| "unknown".into());
            tracing::error!(panic = message, %location, "panicked");
        }));
    }
}

/// Resolves on SIGINT (Ctrl-C) or SIGTERM. The handlers are installed when this is
/// called, not when the future is first polled: a signal that arrives between the two is
/// not lost (nor does it then kill the process without a graceful shutdown).
pub fn shutdown_signal() -> impl std::future::Future<Output = ()> + Send + 'static {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        let interrupt = signal(SignalKind::interrupt()).ok();
        let terminate = signal(SignalKind::terminate()).ok();
        async move {
            let wait = |s: Option<tokio::signal::unix::Signal>| async move {
                match s {
                    Some(mut s) => {
                        s.recv().await;
                    }
                    None => std::future::pending::<()>().await,
                }
            };
            tokio::select! {
                () = wait(interrupt) => {},
                () = wait(terminate) => {},
            }
        }
    }
    #[cfg(not(unix))]
    async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    }
}

/// One shutdown signal shared by the start, the scheduler and the server: the signal is
/// awaited once (and logged once), each of the returned futures resolves after it.
fn shared_shutdown() -> (
    impl std::future::Future<Output = ()> + Send + 'static,
    impl std::future::Future<Output = ()> + Send + 'static,
    impl std::future::Future<Output = ()> + Send + 'static,
) {
    let signal = shutdown_signal();
    let (tx, rx) = tokio::sync::watch::channel(false);
    tokio::spawn(async move {
        signal.await;
        tracing::info!(
            "shutdown signal received; finishing in-flight requests (at most {} s)",
            api::SHUTDOWN_GRACE.as_secs()
        );
        let _ = tx.send(true);
    });
    let after = |mut rx: tokio::sync::watch::Receiver<bool>| async move {
        // An error: the sender is gone without a signal (the runtime is ending).
        let _ = rx.wait_for(|signalled| *signalled).await;
    };
    (after(rx.clone()), after(rx.clone()), after(rx))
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
    // From here a SIGTERM is a graceful shutdown, even during the start.
    let (start_shutdown, scheduler_shutdown, server_shutdown) = shared_shutdown();
    if !settings.static_dir.is_dir() {
        tracing::warn!(dir = %settings.static_dir.display(), "static dir not found; serving the API only");
    }
    // Bound first: a start that fails on a port in use leaves the database as it was (not
    // created, migrated or loaded).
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
    settings
        .jobs
        .check_products_dir()
        .map_err(ConfigError::from)?;
    // The open waits out another process's write lock (minutes at most; connections
    // queue meanwhile); a shutdown stops the wait, and a migration it cuts short is rolled
    // back whole.
    let opened = tokio::select! {
        opened = api::open_store(&settings) => opened,
        () = start_shutdown => {
            tracing::info!("stopped before the database was opened");
            return Ok(());
        }
    };
    let store = opened.map_err(|e| match e {
        api::OpenError::Store(source) => ServeError::Store {
            path: settings.db.display().to_string(),
            source,
        },
        api::OpenError::Bundled(m) => ServeError::Bundled(m),
    })?;
    tracing::info!(%addr, db = %settings.db.display(), "spinaxis serving");
    let jobs_settings = settings.jobs.clone();
    // Each of the slots of long computations (the shared ones and the nightly one) gets
    // its share of the cores.
    crate::model::set_compute_threads(jobs_settings.compute_threads_or(
        crate::api::simulations::MAX_CONCURRENT_SIMULATIONS + crate::api::work_jobs::NIGHTLY_SLOTS,
    ));
    let state = AppState::new(store.clone(), settings);
    let work_jobs = state.work_jobs.clone();
    // The scheduler's runs take the nightly slot of the nightly runs over HTTP (never
    // waiting behind the other long computations) and stop at shutdown too.
    let scheduler_work = crate::work::Work::new();
    let scheduler = crate::jobs::service::spawn_scheduler(
        store.clone(),
        &jobs_settings,
        crate::jobs::schedule::SystemClock,
        scheduler_shutdown,
        work_jobs.nightly_slots(),
        scheduler_work.clone(),
    );
    let app = api::app(state);
    let ending_jobs = work_jobs.clone();
    // A shutdown interrupts the long computations, so in-flight requests and a scheduled
    // nightly job end within a second; an interrupted nightly job runs again at the next
    // start (its recovery), an interrupted job of the runner reads `interrupted`.
    let shutdown = async move {
        server_shutdown.await;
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
