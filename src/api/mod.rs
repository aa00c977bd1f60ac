//! The HTTP API under `/api/v1` (axum), `/health`, the OpenAPI document and its offline
//! docs page, and the dashboard's static files.
//!
//! [`app`] builds the whole router (tests call it without a socket); [`serve`] runs it on
//! a listener until a shutdown future resolves, finishing in-flight requests. Handlers
//! hold no SQL (that is [`crate::store`]) and no physics (that is [`crate::predict`] and
//! [`crate::physics`]); long computations run on `spawn_blocking`.

pub mod auth;
pub mod dto;
pub mod elements;
pub mod error;
pub mod evaluation;
pub mod extract;
pub mod jobs;
pub mod metrics;
pub mod openapi_truth;
pub mod paging;
pub mod records;
pub mod runs;
pub mod satellites;
pub mod simulations;
pub mod space_weather;
pub mod tokens;
pub mod validate;
pub mod work_jobs;

use std::collections::HashMap;
use std::future::Future;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::body::{Body, Bytes};
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::services::ServeDir;
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::{DefaultOnFailure, DefaultOnResponse, TraceLayer};
use utoipa::openapi::security::{Http, HttpAuthScheme, SecurityScheme};
use utoipa::{Modify, OpenApi, ToSchema};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::config::Settings;
use crate::predict::Mode;
use crate::store::Store;
use error::{ApiError, ErrorBody};

/// Shared state of every handler (cheap to clone).
#[derive(Clone)]
pub struct AppState {
    /// The database.
    pub store: Store,
    /// The validated settings.
    pub settings: Arc<Settings>,
    /// Serialized latest-run predictions keyed by (satellite, mode), each with the run id
    /// it was made from, when that id was last checked against the database and the
    /// store's [`Store::runs_generation`] then. A run stored or deleted by this process
    /// (a request, a work job, the nightly jobs, the scheduler) is seen at once; one
    /// stored by another process (`spinaxis nightly` from cron) within
    /// [`runs::CACHE_REVALIDATE`].
    pub(crate) predictions_cache: Arc<Mutex<PredictionsCache>>,
    /// The bounded runner of long computations (simulations, prediction runs, nightly
    /// runs), with the slots they share.
    pub work_jobs: work_jobs::WorkJobs,
    /// Requests by route and status, and their latencies (`/metrics`).
    pub(crate) http_metrics: metrics::HttpMetrics,
}

/// (satellite, mode) → (run id, serialized run with rows, when the id was last checked,
/// the store's runs generation then).
pub(crate) type PredictionsCache = HashMap<(String, Mode), (i64, Bytes, std::time::Instant, u64)>;

impl AppState {
    /// Forgets the cached predictions of a satellite (after a run or a deletion).
    pub(crate) fn invalidate_predictions(&self, satellite: &str) {
        if let Ok(mut c) = self.predictions_cache.lock() {
            c.retain(|(name, _), _| name != satellite);
        }
    }
}

impl AppState {
    /// State over an opened store.
    pub fn new(store: Store, settings: Settings) -> AppState {
        AppState {
            store: store.clone(),
            predictions_cache: Arc::default(),
            http_metrics: metrics::HttpMetrics::default(),
            work_jobs: work_jobs::WorkJobs::new(
                store.clone(),
                Duration::from_millis(settings.sync_wait_ms),
                crate::jobs::instance::short_id(),
            )
            .with_time_limit(Duration::from_secs(settings.job_time_limit_s)),
            settings: Arc::new(settings),
        }
    }
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "spinaxis",
        description = "Spin-axis attitude prediction for spin-stabilized satellites (SCD1, SCD2). \
            Angles in degrees, spin rates in rpm, dates YYYY-MM-DD (00:00 UTC). Reads are open; \
            writes need `Authorization: Bearer <token>` (operator: records, runs, simulations; \
            admin: also satellites and tokens). Errors are `{\"error\": {\"code\", \"message\", \"field\", \"row\"}}`."
    ),
    paths(health, metrics::metrics),
    components(schemas(ErrorBody, HealthResponse)),
    modifiers(&BearerScheme),
    tags(
        (name = "satellites", description = "Satellite parameters"),
        (name = "records", description = "The control centre's daily attitude records"),
        (name = "predictions", description = "Runs of the daily prediction engine"),
        (name = "simulations", description = "The numerical attitude propagator"),
        (name = "elements", description = "Orbital element sets (TLE, CCSDS OMM) propagated by SGP4"),
        (name = "space weather", description = "Daily TD88 inputs (F10.7, 81-day mean, Kp)"),
        (name = "tokens", description = "API tokens (admin)"),
        (name = "system", description = "Health")
    )
)]
struct ApiDoc;

struct BearerScheme;

impl Modify for BearerScheme {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(Http::new(HttpAuthScheme::Bearer)),
        );
    }
}

/// The API's routes with their OpenAPI description (`/health` is added in [`app`]).
fn api_routes() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .merge(jobs::routes())
        .routes(routes!(
            satellites::list_satellites,
            satellites::create_satellite
        ))
        .routes(routes!(
            satellites::get_satellite,
            satellites::put_satellite,
            satellites::delete_satellite
        ))
        .routes(routes!(records::list_records, records::import_records))
        .routes(routes!(
            records::get_record,
            records::put_record,
            records::delete_record
        ))
        .routes(routes!(
            elements::list_element_sets,
            elements::upload_element_sets
        ))
        .routes(routes!(elements::delete_element_set))
        .routes(routes!(runs::list_models))
        .routes(routes!(runs::list_runs))
        .routes(routes!(runs::get_run))
        .routes(routes!(runs::latest_predictions, runs::post_prediction))
        .routes(routes!(evaluation::get_evaluation))
        .routes(routes!(simulations::post_simulation))
        .routes(routes!(
            space_weather::list_space_weather,
            space_weather::post_space_weather
        ))
        .routes(routes!(tokens::list_tokens, tokens::post_token))
        .routes(routes!(tokens::delete_token))
}

/// The OpenAPI document of the API.
pub fn openapi() -> utoipa::openapi::OpenApi {
    let mut doc = api_routes().into_openapi();
    openapi_truth::complete(
        &mut doc,
        Settings::for_db(Default::default()).max_simulation_s,
    );
    doc
}

/// The whole application: `/api/v1/…`, `/health`, `/api/v1/openapi.json`,
/// `/api/v1/docs`, and the static dashboard at `/`, with request ids, tracing, a body
/// limit, a time limit and panic catching.
pub fn app(state: AppState) -> Router {
    let (api, mut openapi) = api_routes().split_for_parts();
    openapi_truth::complete(&mut openapi, state.settings.max_simulation_s);
    let openapi_json = Bytes::from(openapi.to_pretty_json().unwrap_or_else(|_| "{}".into()));
    let declared_queries = Arc::new(extract::DeclaredQueries::from_openapi(&openapi));
    let limit = state.settings.body_limit_bytes;
    let timeout = Duration::from_secs(state.settings.request_timeout_s);
    let static_files = ServeDir::new(&state.settings.static_dir)
        .append_index_html_on_directories(true)
        .not_found_service(axum::routing::any(not_found).with_state(()));

    Router::new()
        .merge(api)
        .route("/health", get(health))
        .route(
            "/api/v1/openapi.json",
            get(move || {
                let body = openapi_json.clone();
                async move { ([(header::CONTENT_TYPE, HeaderValue::from_static("application/json"))], body) }
            }),
        )
        .route("/api/v1/docs", get(|| async { Html(include_str!("docs.html")) }))
        .route("/api/v1", get(|| async { axum::response::Redirect::temporary("/api/v1/docs") }))
        .route("/api/v1/{*rest}", axum::routing::any(not_found))
        .route("/metrics", get(metrics::metrics))
        .route_layer(middleware::from_fn_with_state(
            declared_queries,
            extract::refuse_undeclared_query,
        ))
        .route_layer(middleware::from_fn_with_state(
            state.http_metrics.clone(),
            metrics::track,
        ))
        .fallback_service(static_files)
        .layer(middleware::from_fn(refuse_entity_tag_preconditions))
        .layer(middleware::from_fn_with_state(limit, refuse_undecodable_bodies))
        .layer(DefaultBodyLimit::max(limit))
        .layer(RequestBodyLimitLayer::new(limit))
        .layer(TimeoutLayer::with_status_code(StatusCode::REQUEST_TIMEOUT, timeout))
        .layer(middleware::from_fn_with_state(limit, json_errors))
        .layer(CatchPanicLayer::custom(panic_response))
        .layer(PropagateRequestIdLayer::x_request_id())
        .layer(
            TraceLayer::new_for_http()
                .make_span_with(|req: &Request<Body>| {
                    let id = req.headers().get("x-request-id").and_then(|v| v.to_str().ok()).unwrap_or("-");
                    // `token`: the caller's token name, once authenticated (auth.rs).
                    tracing::info_span!("request", method = %req.method(), uri = %req.uri(), request_id = %id, token = tracing::field::Empty)
                })
                .on_response(DefaultOnResponse::new().level(tracing::Level::INFO))
                // A 5xx is logged at WARN here: a routine 503 (store_busy, jobs_busy) is
                // no alert, and the handlers log a real failure's detail at ERROR
                // (`ApiError::internal`, a panic).
                .on_failure(DefaultOnFailure::new().level(tracing::Level::WARN)),
        )
        .layer(SetRequestIdLayer::x_request_id(MakeRequestUuid))
        .layer(middleware::from_fn(drop_unsafe_request_id))
        .with_state(state)
}

/// Refuses a conditional request the server cannot honour, 412 with nothing done. It
/// sends no `ETag`, so an `If-Match` naming tags names none of the resource's (false,
/// RFC 9110 §13.1.1), whatever the method; and it has no conditional writes, so an
/// `If-Match: *` or any `If-None-Match` on a write (PUT, POST, DELETE) — "only if it
/// exists", "only if it does not" — is refused rather than ignored, which would let a
/// guarded write overwrite, create or delete what the client meant to leave alone. A
/// read's `If-None-Match` never matches and is answered in full.
async fn refuse_entity_tag_preconditions(req: Request<Body>, next: Next) -> Response {
    let headers = req.headers();
    let names_tags = headers
        .get_all(header::IF_MATCH)
        .iter()
        .any(|v| v.to_str().map_or(true, |t| t.trim() != "*"));
    let write = !(req.method().is_safe());
    let conditional_write = write
        && (headers.contains_key(header::IF_MATCH) || headers.contains_key(header::IF_NONE_MATCH));
    if names_tags || conditional_write {
        let which = if headers.contains_key(header::IF_MATCH) {
            "If-Match"
        } else {
            "If-None-Match"
        };
        return ApiError::precondition_failed(
            which,
            format!(
                "this server sends no entity tags (ETag) and has no conditional writes, so \
                 {which} cannot be honoured; nothing was done: send the request without it"
            ),
        )
        .into_response();
    }
    next.run(req).await
}

/// Longest client-chosen `x-request-id` kept (characters).
pub const MAX_REQUEST_ID_CHARS: usize = 128;

/// Whether a client's `x-request-id` is kept as the request's id: 1 to
/// [`MAX_REQUEST_ID_CHARS`] visible ASCII characters other than `"` and `\` (a UUID, a
/// trace id, Apache's `@`, chi's `host/…-000001`, Kong's `uuid#n`, base64). Any other
/// text is no id: written into the log line as it came, a space in it would start a
/// forged field (`x token=adm` read like an admin's request), a control character a
/// forged line, and a long one would bloat every line.
pub fn is_safe_request_id(id: &str) -> bool {
    (1..=MAX_REQUEST_ID_CHARS).contains(&id.len())
        && id
            .bytes()
            .all(|b| b.is_ascii_graphic() && b != b'"' && b != b'\\')
}

/// Removes a client's `x-request-id` that [`is_safe_request_id`] refuses, so that the
/// request gets a generated one (a UUID), logged and answered like any other.
async fn drop_unsafe_request_id(mut req: Request<Body>, next: Next) -> Response {
    let unsafe_id = req
        .headers()
        .get_all("x-request-id")
        .iter()
        .any(|v| !v.to_str().is_ok_and(is_safe_request_id))
        || req.headers().get_all("x-request-id").iter().count() > 1;
    if unsafe_id {
        req.headers_mut().remove("x-request-id");
    }
    next.run(req).await
}

/// Refuses a request whose `Content-Encoding` is other than `identity`, or whose body is
/// declared in a charset it cannot be read in as UTF-8: the server decodes no coding and
/// reads every text body as UTF-8, and a gzip or Latin-1 body read as UTF-8 would be
/// refused for the wrong reason, or worse, read with other characters. UTF-8 and US-ASCII
/// are read as they are; a body declared in an ASCII-compatible charset (ISO 8859,
/// Windows code pages: some clients declare one by default) is read when every byte of it
/// is ASCII, which is then the same text; any other charset (UTF-16, …) or a non-ASCII
/// byte under one of those is refused. A request without a body is not examined. 415
/// naming the header.
async fn refuse_undecodable_bodies(
    State(limit): State<usize>,
    req: Request,
    next: Next,
) -> Response {
    let codings: Vec<String> = req
        .headers()
        .get_all(header::CONTENT_ENCODING)
        .iter()
        .flat_map(|v| {
            String::from_utf8_lossy(v.as_bytes())
                .split(',')
                .map(|c| c.trim().to_ascii_lowercase())
                .filter(|c| !c.is_empty())
                .collect::<Vec<_>>()
        })
        .collect();
    if let Some(coding) = codings.iter().find(|c| *c != "identity") {
        return ApiError::unsupported_media_type(format!(
            "Content-Encoding '{coding}' is not supported: send the body unencoded (identity)"
        ))
        .with_field("Content-Encoding")
        .into_response();
    }
    let charset = extract::content_type(req.headers()).and_then(|(_, charset)| charset);
    let has_body = req.headers().contains_key(header::TRANSFER_ENCODING)
        || req
            .headers()
            .get(header::CONTENT_LENGTH)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.trim() != "0");
    let req = match charset {
        Some(charset) if has_body && !UTF8_CHARSETS.contains(&charset.as_str()) => {
            let refused = || {
                ApiError::unsupported_media_type(format!(
                    "charset '{charset}' is not supported: send the body as UTF-8 (charset=utf-8, or no charset)"
                ))
                .with_field("Content-Type")
                .into_response()
            };
            if !ascii_compatible(&charset) {
                return refused();
            }
            let (parts, body) = req.into_parts();
            let Ok(bytes) = axum::body::to_bytes(body, limit).await else {
                return ApiError::payload_too_large(limit).into_response();
            };
            if !bytes.is_ascii() {
                return refused();
            }
            Request::from_parts(parts, Body::from(bytes))
        }
        _ => req,
    };
    next.run(req).await
}

/// The charset names under which a body is UTF-8 as it is (US-ASCII is a subset).
const UTF8_CHARSETS: [&str; 6] = [
    "utf-8",
    "utf8",
    "unicode-1-1-utf-8",
    "us-ascii",
    "ascii",
    "ansi_x3.4-1968",
];

/// Whether `charset` (lower case) encodes ASCII as ASCII: the ISO 8859 parts and the
/// Windows code pages, under their usual names.
fn ascii_compatible(charset: &str) -> bool {
    charset.starts_with("iso-8859-")
        || charset.starts_with("iso8859-")
        || charset.starts_with("windows-125")
        || charset.starts_with("cp125")
        || ["latin1", "latin-1", "l1", "iso_8859-1"].contains(&charset)
}

async fn not_found() -> ApiError {
    ApiError::not_found("no such resource")
}

/// Rewrites error responses made outside the handlers (body limit 413, timeout 408,
/// method not allowed 405, …) into the API's JSON error form.
async fn json_errors(State(limit): State<usize>, req: Request, next: Next) -> Response {
    let response = next.run(req).await;
    let status = response.status();
    let is_json = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json"));
    if !(status.is_client_error() || status.is_server_error()) || is_json {
        return response;
    }
    let err = match status {
        StatusCode::PAYLOAD_TOO_LARGE => ApiError::payload_too_large(limit),
        StatusCode::METHOD_NOT_ALLOWED => ApiError::new(
            status,
            "method_not_allowed",
            "method not allowed on this resource",
        ),
        StatusCode::REQUEST_TIMEOUT => {
            ApiError::new(status, "timeout", "the request took too long")
        }
        StatusCode::NOT_FOUND => ApiError::not_found("no such resource"),
        s if s.is_server_error() => ApiError::new(s, "internal", "internal server error"),
        s => ApiError::new(
            s,
            "bad_request",
            s.canonical_reason().unwrap_or("bad request"),
        ),
    };
    let mut out = err.into_response();
    if let Some(allow) = response.headers().get(header::ALLOW) {
        out.headers_mut().insert(header::ALLOW, allow.clone());
    }
    out
}

fn panic_response(_err: Box<dyn std::any::Any + Send + 'static>) -> Response {
    tracing::error!("a request handler panicked");
    ApiError::new(
        StatusCode::INTERNAL_SERVER_ERROR,
        "internal",
        "internal server error",
    )
    .into_response()
}

/// Body of `/health`.
#[derive(Debug, Serialize, ToSchema)]
pub struct HealthResponse {
    /// `ok` or `degraded`.
    pub status: &'static str,
    /// `ok`; `unreachable` (the database did not answer a read of a table in time, or
    /// answered an error); `file_changed` (the file at the database's path is no longer
    /// the one the server opened: deleted, replaced or overwritten).
    pub database: &'static str,
    /// Why the database is not `ok` (absent when it is).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<&'static str>,
    /// The server's version.
    pub version: &'static str,
}

/// How long `/health` waits for the database's answer before it reports it unreachable.
const HEALTH_DB_TIMEOUT: Duration = Duration::from_secs(2);

/// Liveness and the database's health: 200 when the file at the database's path is still
/// the one the server opened (same device and inode, an SQLite header) and a row of a
/// table is read within 2 s, else 503.
#[utoipa::path(get, path = "/health", tag = "system",
    responses((status = 200, body = HealthResponse), (status = 503, body = HealthResponse)))]
pub async fn health(State(state): State<AppState>) -> (StatusCode, Json<HealthResponse>) {
    let version = env!("CARGO_PKG_VERSION");
    let degraded = |database, reason| {
        (
            StatusCode::SERVICE_UNAVAILABLE,
            Json(HealthResponse {
                status: "degraded",
                database,
                reason: Some(reason),
                version,
            }),
        )
    };
    match tokio::time::timeout(HEALTH_DB_TIMEOUT, state.store.ping()).await {
        Ok(Ok(())) => (
            StatusCode::OK,
            Json(HealthResponse {
                status: "ok",
                database: "ok",
                reason: None,
                version,
            }),
        ),
        Ok(Err(e @ crate::store::StoreError::FileGone { .. })) => {
            tracing::error!(error = %e, "health: the database file is no longer the one opened; writes are not kept");
            degraded(
                "file_changed",
                "the database file was deleted, replaced or overwritten under the running server",
            )
        }
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "health: database unreachable");
            degraded("unreachable", "the database answered an error")
        }
        Err(_) => {
            tracing::warn!(
                timeout_ms = HEALTH_DB_TIMEOUT.as_millis() as u64,
                "health: database unreachable (no answer in time)"
            );
            degraded("unreachable", "the database did not answer in time")
        }
    }
}

/// Why [`open_store`] failed (see [`crate::store::OpenError`]).
pub use crate::store::OpenError;

/// Opens (creating and migrating) the database of `settings` and, unless disabled,
/// loads the bundled SCD1/SCD2 data once per database
/// ([`Store::open_loading_bundled`], the one way the server and `spinaxis nightly` open
/// their store).
pub async fn open_store(settings: &Settings) -> Result<Store, OpenError> {
    let store = Store::open_loading_bundled(&settings.db, settings.load_bundled).await?;
    // Jobs of the runner left by a process that is gone are ended at once: failed (their
    // input is not kept: their clients submit them again), or succeeded for a prediction
    // job that had stored its run.
    // A write lock of another process is waited out as the open's (recovery writes only
    // when such jobs are left).
    crate::store::sqlite_error::wait_out_busy(
        "recovering interrupted jobs",
        crate::store::sqlite_error::START_BUSY_WAIT,
        || work_jobs::recover_interrupted(&store),
    )
    .await
    .map_err(OpenError::Store)?;
    Ok(store)
}

/// How long a client has to send a request's headers (from the connection's start, or
/// from the end of its previous response) before its connection is closed: a client that
/// never finishes its headers holds no connection, file descriptor or shutdown.
pub const HEADER_READ_TIMEOUT: Duration = Duration::from_secs(10);

/// How long the open connections have to finish after the shutdown signal before the
/// rest are closed: below Docker's 10 s (and systemd's 90 s) wait before SIGKILL.
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(8);

/// The time limits of the server's connections ([`serve_with_limits`]).
#[derive(Debug, Clone, Copy)]
pub struct ConnectionLimits {
    /// See [`HEADER_READ_TIMEOUT`].
    pub header_read_timeout: Duration,
    /// See [`SHUTDOWN_GRACE`].
    pub shutdown_grace: Duration,
}

impl Default for ConnectionLimits {
    fn default() -> Self {
        ConnectionLimits {
            header_read_timeout: HEADER_READ_TIMEOUT,
            shutdown_grace: SHUTDOWN_GRACE,
        }
    }
}

/// Serves `app` on `listener` until `shutdown` resolves, then stops accepting and lets
/// in-flight requests finish within [`SHUTDOWN_GRACE`]; a client has
/// [`HEADER_READ_TIMEOUT`] to send each request's headers.
pub async fn serve<F>(
    listener: tokio::net::TcpListener,
    app: Router,
    shutdown: F,
) -> std::io::Result<()>
where
    F: Future<Output = ()> + Send + 'static,
{
    serve_with_limits(listener, app, shutdown, ConnectionLimits::default()).await
}

/// [`serve`] with the given time limits of the connections (HTTP/1.1).
pub async fn serve_with_limits<F>(
    listener: tokio::net::TcpListener,
    app: Router,
    shutdown: F,
    limits: ConnectionLimits,
) -> std::io::Result<()>
where
    F: Future<Output = ()> + Send + 'static,
{
    use hyper_util::rt::{TokioIo, TokioTimer};
    use hyper_util::server::graceful::GracefulShutdown;
    use hyper_util::service::TowerToHyperService;

    let mut builder = hyper::server::conn::http1::Builder::new();
    builder
        .timer(TokioTimer::new())
        .header_read_timeout(limits.header_read_timeout);
    let graceful = GracefulShutdown::new();
    let mut connections = tokio::task::JoinSet::new();
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        let stream = tokio::select! {
            () = &mut shutdown => break,
            // Finished connections are reaped as they end.
            Some(_) = connections.join_next(), if !connections.is_empty() => continue,
            accepted = listener.accept() => match accepted {
                Ok((stream, _peer)) => stream,
                Err(e) => {
                    accept_error(e).await;
                    continue;
                }
            },
        };
        let _ = stream.set_nodelay(true);
        let service = TowerToHyperService::new(app.clone());
        let connection = graceful.watch(builder.serve_connection(TokioIo::new(stream), service));
        connections.spawn(async move {
            if let Err(e) = connection.await {
                tracing::debug!(error = %e, "connection ended with an error");
            }
        });
    }
    drop(listener);
    tokio::select! {
        () = graceful.shutdown() => {}
        () = tokio::time::sleep(limits.shutdown_grace) => {
            tracing::warn!(
                open = connections.len(),
                "connections still open {} s after the shutdown signal: closing them",
                limits.shutdown_grace.as_secs_f64()
            );
        }
    }
    connections.shutdown().await;
    Ok(())
}

/// A failed `accept`: a connection reset before it was accepted is skipped; anything
/// else (out of file descriptors) is logged and accepting pauses a moment, as
/// `axum::serve` does.
async fn accept_error(e: std::io::Error) {
    use std::io::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::ConnectionRefused | ErrorKind::ConnectionAborted | ErrorKind::ConnectionReset
    ) {
        return;
    }
    tracing::error!(error = %e, "accepting a connection failed");
    tokio::time::sleep(Duration::from_secs(1)).await;
}
