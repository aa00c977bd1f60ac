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
pub async fn start_with(mut settings: Settings) -> TestServer {
    settings.static_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("static");
    let store = api::open_store(&settings).await.expect("open store");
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
        shutdown: Some(tx),
        task,
    }
}

impl TestServer {
    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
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
        let mut req = self.client.request(method, self.url(path));
        if let Some(t) = token {
            req = req.bearer_auth(t);
        }
        if let Some(b) = body {
            req = req.json(&b);
        }
        let r = req.send().await.expect("request");
        let status = r.status();
        (status, r.json().await.unwrap_or(Value::Null))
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
