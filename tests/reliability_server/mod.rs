//! A real `spinaxis serve` router on a free 127.0.0.1 port with a temporary database, and
//! small request helpers, for the strict-input and contention tests.
#![allow(dead_code)]

use std::path::PathBuf;

use reqwest::StatusCode;
use serde_json::Value;
use spinaxis::api::{self, AppState};
use spinaxis::config::Settings;
use spinaxis::store::{Role, Store};
use tokio::sync::oneshot;

pub struct TestServer {
    pub base: String,
    pub store: Store,
    pub client: reqwest::Client,
    pub dir: tempfile::TempDir,
    shutdown: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

/// Starts a server over a new database in a temporary folder (bundled data loaded);
/// `tune` may change the settings first.
pub async fn start(tune: impl FnOnce(&mut Settings)) -> TestServer {
    start_busy_timeout(tune, None).await
}

/// [`start`], the store opened with `busy_timeout` when given.
pub async fn start_busy_timeout(
    tune: impl FnOnce(&mut Settings),
    busy_timeout: Option<std::time::Duration>,
) -> TestServer {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut settings = Settings::for_db(dir.path().join("spinaxis.db"));
    settings.static_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("static");
    tune(&mut settings);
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
    let task = tokio::spawn(api::serve(listener, app, async move {
        let _ = rx.await;
    }));
    TestServer {
        base,
        store,
        client: reqwest::Client::new(),
        dir,
        shutdown: Some(tx),
        task,
    }
}

impl TestServer {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }
    pub async fn token(&self, name: &str, role: Role) -> String {
        api::auth::create_token(&self.store, name, role)
            .await
            .expect("store")
            .expect("token")
    }
    pub async fn get(&self, path: &str) -> (StatusCode, Value) {
        let r = self.client.get(self.url(path)).send().await.expect("GET");
        let status = r.status();
        (status, r.json().await.unwrap_or(Value::Null))
    }
    /// A request with a bearer token and a raw body of the given content type.
    pub async fn raw(
        &self,
        method: reqwest::Method,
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
    /// A JSON request (`Content-Type: application/json`).
    pub async fn json(
        &self,
        method: reqwest::Method,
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
    pub async fn stop(mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        self.task.await.expect("join").expect("serve");
        self.store.close().await;
    }
}

/// Asserts a 422 whose error names `field`.
#[track_caller]
pub fn assert_422_naming(status: StatusCode, v: &Value, field: &str, what: &str) {
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{what}: {v}");
    assert_eq!(v["error"]["field"], field, "{what}: {v}");
    let message = v["error"]["message"].as_str().unwrap_or_default();
    assert!(!message.is_empty(), "{what}: {v}");
    assert!(!message.contains("premature end of input"), "{what}: {v}");
}
