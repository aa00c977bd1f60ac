//! The real server (the same router and `serve` function as the binary) on a free
//! 127.0.0.1 port with a temporary SQLite database, and a client for it.

use std::path::{Path, PathBuf};

use reqwest::{Method, StatusCode};
use serde_json::Value;
use spinaxis::api::{self, AppState};
use spinaxis::config::Settings;
use spinaxis::store::{Role, Store};
use tokio::sync::oneshot;

/// A running server and a client for it.
pub struct TestServer {
    pub base: String,
    pub store: Store,
    pub client: reqwest::Client,
    /// The temporary folder holding the database, when the server made it ([`fresh`]).
    pub dir: Option<tempfile::TempDir>,
    shutdown: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

/// A temporary directory and the path of a database file inside it (not yet created).
/// Keep the directory alive as long as the database is used.
pub fn temp_db() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("spinaxis.db");
    (dir, path)
}

/// Starts the server on the database `db` with default settings.
pub async fn start(db: &Path) -> TestServer {
    start_with(Settings::for_db(db.to_path_buf())).await
}

/// Starts the server with `settings`, serving the dashboard from the repository's `static/`.
pub async fn start_with(settings: Settings) -> TestServer {
    start_with_busy_timeout(settings, None).await
}

/// Starts the server over a new database in its own temporary folder (bundled data
/// loaded, kept as long as the server); `tune` may change the settings first.
pub async fn fresh(tune: impl FnOnce(&mut Settings)) -> TestServer {
    fresh_with_busy_timeout(tune, None).await
}

/// [`fresh`], the store opened with `busy_timeout` when given.
pub async fn fresh_with_busy_timeout(
    tune: impl FnOnce(&mut Settings),
    busy_timeout: Option<std::time::Duration>,
) -> TestServer {
    let (dir, db) = temp_db();
    let mut settings = Settings::for_db(db);
    tune(&mut settings);
    let mut srv = start_with_busy_timeout(settings, busy_timeout).await;
    srv.dir = Some(dir);
    srv
}

/// [`start_with`], the store reopened with `busy_timeout` (after the migrations and the
/// bundled data) when given.
pub async fn start_with_busy_timeout(
    settings: Settings,
    busy_timeout: Option<std::time::Duration>,
) -> TestServer {
    start_with_limits(settings, busy_timeout, api::ConnectionLimits::default()).await
}

/// [`start_with_busy_timeout`], the connections under `limits`.
pub async fn start_with_limits(
    mut settings: Settings,
    busy_timeout: Option<std::time::Duration>,
    limits: api::ConnectionLimits,
) -> TestServer {
    settings.static_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("static");
    let mut store = api::open_store(&settings).await.expect("open store");
    if let Some(busy) = busy_timeout {
        store.close().await;
        store = Store::open_with_busy_timeout(&settings.db, busy)
            .await
            .expect("reopen store");
    }
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let base = format!("http://{}", listener.local_addr().expect("addr"));
    let (tx, rx) = oneshot::channel::<()>();
    let app = api::app(AppState::new(store.clone(), settings));
    let task = tokio::spawn(api::serve_with_limits(
        listener,
        app,
        async move {
            let _ = rx.await;
        },
        limits,
    ));
    TestServer {
        base,
        store,
        client: reqwest::Client::new(),
        dir: None,
        shutdown: Some(tx),
        task,
    }
}

impl TestServer {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// A second connection to the server's own database (one in its own folder) holding
    /// SQLite's write lock, as another process writing would: `ROLLBACK` on it releases
    /// the lock.
    pub async fn hold_write_lock(&self) -> sqlx::SqliteConnection {
        use sqlx::Connection;
        let db = self
            .dir
            .as_ref()
            .expect("own folder")
            .path()
            .join("spinaxis.db");
        let mut holder = sqlx::SqliteConnection::connect(&format!("sqlite://{}", db.display()))
            .await
            .expect("second connection");
        sqlx::query("BEGIN IMMEDIATE")
            .execute(&mut holder)
            .await
            .expect("take the write lock");
        holder
    }

    /// GET `path`: status and JSON body (`Null` when the body is not JSON).
    pub async fn get(&self, path: &str) -> (StatusCode, Value) {
        self.send(Method::GET, path, None, None).await
    }

    /// A request with an optional bearer token and a JSON body.
    pub async fn send(
        &self,
        method: Method,
        path: &str,
        token: Option<&str>,
        body: Option<Value>,
    ) -> (StatusCode, Value) {
        let (status, _, v) = self.send_with_headers(method, path, token, body).await;
        (status, v)
    }

    /// As [`Self::send`], with the answer's headers.
    pub async fn send_with_headers(
        &self,
        method: Method,
        path: &str,
        token: Option<&str>,
        body: Option<Value>,
    ) -> (StatusCode, reqwest::header::HeaderMap, Value) {
        let mut req = self.client.request(method, self.url(path));
        if let Some(t) = token {
            req = req.bearer_auth(t);
        }
        if let Some(b) = body {
            req = req.json(&b);
        }
        let r = req.send().await.expect("request");
        let status = r.status();
        let headers = r.headers().clone();
        (status, headers, r.json().await.unwrap_or(Value::Null))
    }

    /// POST a CSV body with a bearer token.
    pub async fn post_csv(&self, path: &str, token: &str, csv: &str) -> (StatusCode, Value) {
        let r = self
            .client
            .post(self.url(path))
            .bearer_auth(token)
            .header("content-type", "text/csv")
            .body(csv.to_owned())
            .send()
            .await
            .expect("POST csv");
        let status = r.status();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// A request with a bearer token and a raw body of the given content type (none
    /// when `content_type` is `None`).
    pub async fn raw(
        &self,
        method: Method,
        path: &str,
        token: &str,
        content_type: Option<&str>,
        body: impl Into<reqwest::Body>,
    ) -> (StatusCode, Value) {
        let mut req = self
            .client
            .request(method, self.url(path))
            .bearer_auth(token)
            .body(body);
        if let Some(ct) = content_type {
            req = req.header("content-type", ct);
        }
        let r = req.send().await.expect("request");
        let status = r.status();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// A JSON request (`Content-Type: application/json`) with a bearer token.
    pub async fn json(
        &self,
        method: Method,
        path: &str,
        token: &str,
        body: &Value,
    ) -> (StatusCode, Value) {
        self.raw(
            method,
            path,
            token,
            Some("application/json"),
            body.to_string(),
        )
        .await
    }

    /// GET `path` as text: status, content type and body.
    pub async fn text(&self, path: &str) -> (StatusCode, String, String) {
        let r = self.client.get(self.url(path)).send().await.expect("GET");
        let status = r.status();
        let content_type = r
            .headers()
            .get("content-type")
            .map(|v| v.to_str().unwrap_or("").to_string())
            .unwrap_or_default();
        (status, content_type, r.text().await.expect("body"))
    }

    /// A new API token of `role`, stored in the server's database.
    pub async fn token(&self, name: &str, role: Role) -> String {
        api::auth::create_token(&self.store, name, role)
            .await
            .expect("store")
            .expect("token")
    }

    /// The number of records of `sat` the API lists.
    pub async fn record_count(&self, sat: &str) -> usize {
        let (s, v) = self.get(&format!("/api/v1/satellites/{sat}/records")).await;
        assert_eq!(s, StatusCode::OK, "{v}");
        v.as_array().expect("array").len()
    }

    /// Shuts the server down gracefully and closes the database.
    pub async fn stop(mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        self.task.await.expect("join").expect("serve");
        self.store.close().await;
    }
}

/// Asserts a 422 whose error names `field`, with a message in the API's own words.
#[track_caller]
pub fn assert_422_naming(status: StatusCode, v: &Value, field: &str, what: &str) {
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{what}: {v}");
    assert_eq!(v["error"]["field"], field, "{what}: {v}");
    let message = v["error"]["message"].as_str().unwrap_or_default();
    assert!(!message.is_empty(), "{what}: {v}");
    assert!(!message.contains("premature end of input"), "{what}: {v}");
}
