//! `GET /metrics`: the service's metrics in the Prometheus/OpenMetrics text format
//! (`prometheus-client`): HTTP requests by route (the matched path template, so
//! `/api/v1/satellites/:name` is one series whatever the name), method and status; a
//! latency histogram by route and method; and, read from the store at each scrape, the
//! jobs by kind and outcome with their summed durations, the latest nightly job's status,
//! age and each satellite's status in it, each active satellite's latest record age, and
//! the database's size.

use std::time::Instant;

use axum::extract::{MatchedPath, Request, State};
use axum::http::{HeaderValue, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use prometheus_client::encoding::text::encode;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::Gauge;
use prometheus_client::metrics::histogram::Histogram;
use prometheus_client::registry::{Registry, Unit};

use super::AppState;
use super::error::{ApiError, ErrorBody};

/// Labels of a metric: (name, value) pairs.
type Labels = Vec<(String, String)>;

/// Upper bounds of the request-latency buckets (s).
const LATENCY_BUCKETS_S: [f64; 12] = [
    0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 10.0, 60.0,
];

fn latency_histogram() -> Histogram {
    Histogram::new(LATENCY_BUCKETS_S)
}

/// The in-process HTTP metrics (cheap to clone; clones share the counts).
#[derive(Clone)]
pub struct HttpMetrics {
    requests: Family<Labels, Counter>,
    latency: Family<Labels, Histogram, fn() -> Histogram>,
}

impl Default for HttpMetrics {
    fn default() -> Self {
        HttpMetrics {
            requests: Family::default(),
            latency: Family::new_with_constructor(latency_histogram),
        }
    }
}

/// A route template as a label value: `{name}` written `:name` (`{*rest}` → `:*rest`),
/// so that a label value holds no braces — simple exposition-format parsers split the
/// label set at the first `}`.
fn route_label(template: &str) -> String {
    template.replace('{', ":").replace('}', "")
}

/// A request method as a label: the standard methods by name, any other `other`, so that
/// a client inventing methods cannot add series without bound.
fn method_label(method: &axum::http::Method) -> &'static str {
    use axum::http::Method;
    match *method {
        Method::GET => "GET",
        Method::HEAD => "HEAD",
        Method::POST => "POST",
        Method::PUT => "PUT",
        Method::DELETE => "DELETE",
        Method::PATCH => "PATCH",
        Method::OPTIONS => "OPTIONS",
        Method::TRACE => "TRACE",
        Method::CONNECT => "CONNECT",
        _ => "other",
    }
}

/// Middleware counting every routed request by its matched route, method and status.
pub async fn track(State(metrics): State<HttpMetrics>, req: Request, next: Next) -> Response {
    let route = req
        .extensions()
        .get::<MatchedPath>()
        .map_or_else(|| "unmatched".to_owned(), |p| route_label(p.as_str()));
    let method = method_label(req.method()).to_owned();
    let start = Instant::now();
    let response = next.run(req).await;
    let elapsed_s = start.elapsed().as_secs_f64();
    let status = response.status().as_u16().to_string();
    metrics
        .requests
        .get_or_create(&vec![
            ("route".into(), route.clone()),
            ("method".into(), method.clone()),
            ("status".into(), status),
        ])
        .inc();
    metrics
        .latency
        .get_or_create(&vec![("route".into(), route), ("method".into(), method)])
        .observe(elapsed_s);
    response
}

/// The metrics in the text format.
#[utoipa::path(get, path = "/metrics", tag = "system",
    responses(
        (status = 200, description = "Prometheus/OpenMetrics text format", content_type = "application/openmetrics-text; version=1.0.0; charset=utf-8", body = String),
        (status = 503, body = ErrorBody)))]
pub async fn metrics(State(state): State<AppState>) -> Result<Response, ApiError> {
    let from_store = state.store.metrics().await?;
    let mut registry = Registry::with_prefix("spinaxis");
    let http = &state.http_metrics;
    registry.register(
        "http_requests",
        "HTTP requests by matched route, method and status",
        http.requests.clone(),
    );
    registry.register_with_unit(
        "http_request_duration",
        "HTTP request latency by matched route and method",
        Unit::Seconds,
        http.latency.clone(),
    );
    let runs: Family<Labels, Gauge> = Family::default();
    let durations: Family<Labels, Gauge<f64, std::sync::atomic::AtomicU64>> = Family::default();
    for j in &from_store.jobs {
        let labels = vec![
            ("kind".into(), j.kind.clone()),
            ("outcome".into(), j.status.clone()),
        ];
        runs.get_or_create(&labels).set(j.count);
        durations.get_or_create(&labels).set(j.duration_sum_s);
    }
    registry.register(
        "job_runs",
        "Jobs in the store by kind and outcome (queued, running, succeeded, failed)",
        runs,
    );
    registry.register_with_unit(
        "job_duration",
        "Summed run time of the jobs by kind and outcome",
        Unit::Seconds,
        durations,
    );
    let last_status: Family<Labels, Gauge> = Family::default();
    let last_satellites: Family<Labels, Gauge> = Family::default();
    if let Some(latest) = &from_store.latest_nightly {
        last_status
            .get_or_create(&vec![("status".into(), latest.status.clone())])
            .set(1);
        for (satellite, status) in &latest.satellites {
            last_satellites
                .get_or_create(&vec![
                    ("satellite".into(), satellite.clone()),
                    ("status".into(), status.clone()),
                ])
                .set(1);
        }
    }
    registry.register(
        "last_nightly_job",
        "1 for the status of the most recent nightly job (succeeded when at least one satellite succeeded)",
        last_status,
    );
    registry.register(
        "last_nightly_satellite",
        "1 for each satellite's status (succeeded, stale, failed, deleted; not_run: active but left for a later job) in the most recent nightly job",
        last_satellites,
    );
    // Without a stored nightly job there is no age and no failed count: the samples are
    // left out (a rule must alert on their absence), never 0 ("just ran").
    if let Some(latest) = &from_store.latest_nightly {
        let last_age: Gauge<f64, std::sync::atomic::AtomicU64> = Gauge::default();
        last_age.set(latest.age_s);
        registry.register_with_unit(
            "last_nightly_job_age",
            "Time since the most recent nightly job finished (or started, while it runs); absent without one",
            Unit::Seconds,
            last_age,
        );
        let failed: Gauge = Gauge::default();
        failed.set(i64::try_from(latest.failed_satellites()).unwrap_or(i64::MAX));
        registry.register(
            "last_nightly_failed_satellites",
            "Active satellites the most recent nightly job gave no forecast for: their part failed, or it did not run them",
            failed,
        );
    }
    let record_ages: Family<Labels, Gauge<f64, std::sync::atomic::AtomicU64>> = Family::default();
    for (satellite, age_s) in &from_store.latest_record_ages {
        record_ages
            .get_or_create(&vec![("satellite".into(), satellite.clone())])
            .set(*age_s);
    }
    registry.register_with_unit(
        "satellite_latest_record_age",
        "Time from 00:00 UTC of each active satellite's latest record date to now (a daily determination is about a day old when the next is due); absent for a satellite without records",
        Unit::Seconds,
        record_ages,
    );
    let size: Gauge = Gauge::default();
    size.set(from_store.size_bytes);
    registry.register_with_unit(
        "store_size",
        "Size of the SQLite database",
        Unit::Bytes,
        size,
    );
    let mut body = String::new();
    encode(&mut body, &registry).map_err(|e| ApiError::internal(&e))?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/openmetrics-text; version=1.0.0; charset=utf-8"),
        )],
        body,
    )
        .into_response())
}
