//! The built `spinaxis serve` as a process: long computations as jobs (202, polling,
//! cancel), their CPU work stopping when cancelled or timed out (measured from the
//! server's `/proc/<pid>/stat`), and crash recovery after `kill -9`.

use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::{Value, json};

use crate::support::bin::spinaxis_command;

/// Longest wait for the server to answer `/health` after start (s).
const START_TIMEOUT_S: f64 = 60.0;
/// How long the client of a long simulation waits before it gives up (s).
const CLIENT_GIVES_UP_S: u64 = 2;
/// A cancelled or timed-out computation must stop within this (s) of its cancel.
const STOP_WITHIN_S: f64 = 1.0;
/// Window over which the server's CPU time is measured once the job has stopped (s).
const IDLE_WINDOW_S: f64 = 1.0;
/// Most CPU time (s) the idle server may use over [`IDLE_WINDOW_S`]: polling requests
/// and the runtime's timers only; a computing thread would use the whole window.
const IDLE_CPU_S: f64 = 0.25;
/// A job recovered at start-up after a crash ends within this (s) of the restart.
const RECOVERED_WITHIN_S: f64 = 300.0;

/// `spinaxis serve` on a free port over `db`, with an operator token.
struct Server {
    child: Child,
    base: String,
    token: String,
    client: reqwest::Client,
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

fn operator_token(db: &Path) -> String {
    let name = format!("op{}", free_port());
    let out = spinaxis_command()
        .args([
            "token", "create", "--name", &name, "--role", "operator", "--db",
        ])
        .arg(db)
        .output()
        .expect("token create runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("UTF-8");
    text.split_whitespace()
        .find(|w| w.starts_with("spx_"))
        .unwrap_or_else(|| panic!("no token in {text:?}"))
        .to_string()
}

impl Server {
    async fn start(db: &Path, token: &str, extra: &[&str]) -> Server {
        let port = free_port();
        let child = spinaxis_command()
            .args(["serve", "--bind", &format!("127.0.0.1:{port}"), "--db"])
            .arg(db)
            .args([
                "--static-dir",
                concat!(env!("CARGO_MANIFEST_DIR"), "/static"),
            ])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spinaxis serve starts");
        let s = Server {
            child,
            base: format!("http://127.0.0.1:{port}"),
            token: token.to_string(),
            client: reqwest::Client::new(),
        };
        let t0 = Instant::now();
        loop {
            if let Ok(r) = s.client.get(format!("{}/health", s.base)).send().await
                && r.status() == StatusCode::OK
            {
                return s;
            }
            assert!(
                t0.elapsed().as_secs_f64() < START_TIMEOUT_S,
                "the server did not start"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    fn pid(&self) -> u32 {
        self.child.id()
    }

    async fn send(
        &self,
        method: reqwest::Method,
        path: &str,
        body: Option<Value>,
    ) -> (StatusCode, Option<String>, Value) {
        let mut req = self
            .client
            .request(method, format!("{}{path}", self.base))
            .bearer_auth(&self.token);
        if let Some(b) = body {
            req = req.json(&b);
        }
        let r = req.send().await.expect("request");
        let status = r.status();
        let location = r
            .headers()
            .get("location")
            .and_then(|v| v.to_str().ok())
            .map(str::to_string);
        let body = r.json().await.unwrap_or(Value::Null);
        (status, location, body)
    }

    async fn get(&self, path: &str) -> Value {
        self.send(reqwest::Method::GET, path, None).await.2
    }

    /// Polls the job at `location` until `done(job)`, at most `within_s`.
    async fn poll(&self, location: &str, within_s: f64, done: impl Fn(&Value) -> bool) -> Value {
        let t0 = Instant::now();
        loop {
            let job = self.get(location).await;
            if done(&job) {
                return job;
            }
            assert!(
                t0.elapsed().as_secs_f64() < within_s,
                "job {location} did not get there in {within_s} s: {job}"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// Starts the nightly job `run` over HTTP (answered 202) and waits until it computes
    /// the first satellite's runs (the stage is then the engine's, "predicting from …");
    /// the location of its work job and the id of its stored `running` nightly row.
    async fn nightly_computing(&self, run: &Value) -> (String, i64) {
        let (status, location, job) = self
            .send(
                reqwest::Method::POST,
                "/api/v1/jobs/nightly",
                Some(run.clone()),
            )
            .await;
        assert_eq!(status, StatusCode::ACCEPTED, "{job}");
        let location = location.unwrap();
        self.poll(&location, 60.0, |j| {
            j["state"] == "running" && j["progress"]["fraction"].as_f64().unwrap_or(0.0) > 0.02
        })
        .await;
        let jobs = self.get("/api/v1/jobs").await;
        let row = jobs
            .as_array()
            .and_then(|a| a.iter().find(|j| j["for_date"] == run["date"]))
            .unwrap_or_else(|| panic!("no row for {run}: {jobs}"));
        assert_eq!(row["status"], "running", "{jobs}");
        (location, row["id"].as_i64().unwrap())
    }

    fn kill9(&mut self) {
        self.child.kill().expect("SIGKILL");
        let _ = self.child.wait();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// utime + stime of process `pid` (s), from `/proc/<pid>/stat` fields 14 and 15.
fn cpu_time_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("/proc/<pid>/stat");
    let after = &stat[stat.rfind(')').expect("comm") + 1..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    // Fields 3.. follow the command name: utime is field 14, stime 15 (1-based).
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    ticks / clock_ticks_per_s()
}

fn clock_ticks_per_s() -> f64 {
    let out = std::process::Command::new("getconf")
        .arg("CLK_TCK")
        .output()
        .expect("getconf CLK_TCK (POSIX) runs");
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("CLK_TCK is a number")
}

/// The server's CPU time used over [`IDLE_WINDOW_S`] from now (s).
async fn cpu_over_idle_window(pid: u32) -> f64 {
    let before = cpu_time_s(pid);
    tokio::time::sleep(Duration::from_secs_f64(IDLE_WINDOW_S)).await;
    cpu_time_s(pid) - before
}

fn long_simulation() -> Value {
    json!({"duration_s": 86_400.0, "output_step_s": 600.0, "torque": "both", "rtol": 1e-12})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cancelled_long_simulation_stops_its_cpu_work_within_a_second() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("spinaxis.db");
    let token = operator_token(&db);
    let server = Server::start(&db, &token, &["--sync-wait-ms", "300"]).await;
    let (status, location, job) = server
        .send(
            reqwest::Method::POST,
            "/api/v1/satellites/SCD1/simulations",
            Some(long_simulation()),
        )
        .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{job}");
    let location = location.expect("Location of the job");
    assert_eq!(
        location,
        format!("/api/v1/jobs/{}", job["id"].as_str().unwrap())
    );
    assert_eq!(job["kind"], "simulation");
    assert_eq!(job["satellite"], "SCD1");
    // it computes and reports progress
    let running = server
        .poll(&location, 60.0, |j| {
            j["state"] == "running" && j["progress"]["fraction"].as_f64().unwrap_or(0.0) > 0.0
        })
        .await;
    assert_eq!(running["progress"]["stage"], "torque-free run");
    let (status, _, _) = server
        .send(reqwest::Method::GET, &format!("{location}/result"), None)
        .await;
    assert_eq!(status, StatusCode::CONFLICT);
    // cancel: the job stops within a second, then the process is idle
    let cancelled_at = Instant::now();
    let (status, _, job) = server.send(reqwest::Method::DELETE, &location, None).await;
    assert_eq!(status, StatusCode::OK, "{job}");
    let job = server
        .poll(&location, STOP_WITHIN_S, |j| j["state"] == "cancelled")
        .await;
    let stopped_s = cancelled_at.elapsed().as_secs_f64();
    assert!(
        stopped_s < STOP_WITHIN_S,
        "stopped {stopped_s} s after the cancel"
    );
    assert!(job["finished_at"].is_string());
    let cpu = cpu_over_idle_window(server.pid()).await;
    println!(
        "cancelled 86 400 s simulation: stopped {stopped_s:.3} s after DELETE; server CPU over the next {IDLE_WINDOW_S} s: {cpu:.3} s"
    );
    assert!(
        cpu < IDLE_CPU_S,
        "the server used {cpu} s of CPU in {IDLE_WINDOW_S} s"
    );
    // a finished job cannot be cancelled again
    let (status, _, _) = server.send(reqwest::Method::DELETE, &location, None).await;
    assert_eq!(status, StatusCode::CONFLICT);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_long_simulation_whose_client_gives_up_stops_its_cpu_work_within_a_second() {
    // The request waits for its job longer than its client does (a wait as long as the
    // request time limit is refused at start-up): the client going away drops the
    // request, which cancels the computation.
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("spinaxis.db");
    let token = operator_token(&db);
    let server = Server::start(
        &db,
        &token,
        &["--sync-wait-ms", "600000", "--request-timeout-s", "3600"],
    )
    .await;
    let t0 = Instant::now();
    let gave_up = server
        .client
        .post(format!(
            "{}/api/v1/satellites/SCD1/simulations",
            server.base
        ))
        .bearer_auth(&server.token)
        .json(&long_simulation())
        .timeout(Duration::from_secs(CLIENT_GIVES_UP_S))
        .send()
        .await;
    assert!(
        gave_up.as_ref().is_err_and(|e| e.is_timeout()),
        "{:?}",
        gave_up.map(|r| r.status())
    );
    let answered_s = t0.elapsed().as_secs_f64();
    // Within a second of the client going away the computation has stopped: the CPU time measured from
    // then on stays idle.
    tokio::time::sleep(Duration::from_secs_f64(STOP_WITHIN_S)).await;
    let cpu = cpu_over_idle_window(server.pid()).await;
    println!(
        "given-up 86 400 s simulation: client gone after {answered_s:.2} s; server CPU over {IDLE_WINDOW_S} s from 1 s after it: {cpu:.3} s"
    );
    assert!(
        cpu < IDLE_CPU_S,
        "the server used {cpu} s of CPU in {IDLE_WINDOW_S} s"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nightly_job_killed_mid_run_is_recovered_at_once_by_the_restarted_server() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("spinaxis.db");
    let token = operator_token(&db);
    // `combined` fits before every predicted day of both satellites: many seconds of CPU
    // in this (unoptimised) test build, so the job is surely running when it is killed.
    // (without the scheduler: a start after its time would also run today's night)
    let mut server = Server::start(
        &db,
        &token,
        &[
            "--sync-wait-ms",
            "100",
            "--nightly-model",
            "combined",
            "--no-scheduler",
        ],
    )
    .await;
    let (location, stored_id) = server
        .nightly_computing(&json!({"date": "2002-03-13"}))
        .await;
    server.kill9();

    // Restart at once: the dead owner's job is recovered without waiting for its lease.
    let restarted_at = Instant::now();
    let server = Server::start(
        &db,
        &token,
        &["--nightly-model", "seed001", "--no-scheduler"],
    )
    .await;
    let job = server
        .poll(
            &format!("/api/v1/jobs/{stored_id}"),
            RECOVERED_WITHIN_S,
            |j| j["status"] == "succeeded" || j["status"] == "failed",
        )
        .await;
    let recovered_s = restarted_at.elapsed().as_secs_f64();
    println!(
        "nightly job killed mid-run: recovered and finished {recovered_s:.1} s after the restart"
    );
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["trigger"], "recovery");
    assert_eq!(job["attempts"], 2);
    // The killed server's job of the runner (the 202's `Location`) was failed at start-up,
    // its input not being kept: the client submits it again.
    let (status, _, work_job) = server.send(reqwest::Method::GET, &location, None).await;
    assert_eq!(status, StatusCode::OK, "{work_job}");
    assert_eq!(work_job["state"], "failed", "{work_job}");
    assert_eq!(work_job["kind"], "nightly");
    assert_eq!(work_job["error"]["code"], "interrupted", "{work_job}");
    let message = work_job["error"]["message"].as_str().unwrap_or("");
    assert!(
        message.starts_with("interrupted: the service stopped while it ran"),
        "{message}"
    );
    // Its result is the error the request would have had: the service could not finish
    // it (503 with a wait, not a 500 of the server's own).
    let (status, _, body) = server
        .send(reqwest::Method::GET, &format!("{location}/result"), None)
        .await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    assert_eq!(body["error"]["code"], "interrupted", "{body}");
    let note = job["summary"]["recovered_from"].as_str().unwrap_or("");
    assert!(note.contains("no longer exists"), "{note}");
    // and it can be run again
    let (status, _, rerun) = server
        .send(
            reqwest::Method::POST,
            "/api/v1/jobs/nightly",
            Some(json!({"date": "2002-03-13", "force": true})),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{rerun}");
    // the recovered night had ended: the re-run's attempts count again from 1
    assert_eq!(rerun["attempts"], 1);
}

/// A second nightly run of a date whose job this very server is running is a 409
/// `job_running`, answered at once, that says so and names the job to poll; before, it
/// said the job ran "in another process", which sent an operator looking for a second
/// server.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_nightly_run_of_a_running_date_says_this_server_runs_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("spinaxis.db");
    let token = operator_token(&db);
    let server = Server::start(
        &db,
        &token,
        &[
            "--sync-wait-ms",
            "100",
            "--nightly-model",
            "combined",
            "--no-scheduler",
        ],
    )
    .await;
    let run = json!({"date": "2002-03-13"});
    let (location, stored_id) = server.nightly_computing(&run).await;

    // answered at once, before any job is made for it
    let (status, _, answer) = server
        .send(reqwest::Method::POST, "/api/v1/jobs/nightly", Some(run))
        .await;
    assert_eq!(status, StatusCode::CONFLICT, "{answer}");
    assert_eq!(answer["error"]["code"], "job_running", "{answer}");
    let message = answer["error"]["message"].as_str().unwrap_or("");
    assert!(message.contains("in this server"), "{message}");
    assert!(
        message.contains(&format!("/api/v1/jobs/{stored_id}")),
        "{message}"
    );
    let (status, _, cancelled) = server.send(reqwest::Method::DELETE, &location, None).await;
    assert_eq!(status, StatusCode::OK, "{cancelled}");
}

/// Longest wait for a nightly job a server runs at start-up (a missed night, a recovery)
/// to end or to be computing (s).
const START_JOB_WITHIN_S: f64 = 120.0;

/// Polls `/api/v1/jobs` until a job satisfies `found`, at most `within_s`.
async fn job_listed(server: &Server, within_s: f64, found: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let jobs = server.get("/api/v1/jobs").await;
        if let Some(job) = jobs.as_array().and_then(|a| a.iter().find(|j| found(j))) {
            return job.clone();
        }
        assert!(
            t0.elapsed().as_secs_f64() < within_s,
            "no such job within {within_s} s: {jobs}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// A server started after today's nightly time (a restart or a deploy across it) runs
/// today's job at once, dated as the scheduler dates a firing (the UTC date); before, the
/// night was lost until the next day's firing. `00:00` has always passed by the start.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_server_started_after_the_nightly_time_runs_the_missed_night_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("spinaxis.db");
    let token = operator_token(&db);
    let before = chrono::Utc::now().date_naive();
    let server = Server::start(
        &db,
        &token,
        &["--nightly-schedule", "00:00", "--nightly-model", "seed001"],
    )
    .await;
    let job = job_listed(&server, START_JOB_WITHIN_S, |j| {
        j["trigger"] == "schedule" && j["finished_at"].is_string()
    })
    .await;
    let after = chrono::Utc::now().date_naive();
    let date: chrono::NaiveDate = job["for_date"].as_str().unwrap().parse().unwrap();
    assert!(date == before || date == after, "{job}");
    assert_eq!(job["kind"], "nightly", "{job}");
    // only today's: no earlier night is run at the start
    let jobs = server.get("/api/v1/jobs").await;
    assert_eq!(jobs.as_array().map(Vec::len), Some(1), "{jobs}");
}

/// A nightly job the server runs is cancelled by its row's integer id (here the one its
/// start-up recovery runs after a crash): 200 with the row, `cancelled` once it has
/// stopped; an ended row is 409 `job_finished`, a row another process runs 409
/// `job_elsewhere`, an unknown id 404 saying which ids are taken. Before, every
/// integer id was a 404, as only the runner's job ids were known.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_recovered_nightly_job_is_cancelled_by_its_row_id() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("spinaxis.db");
    let token = operator_token(&db);
    // `combined` fits before every predicted day: the recovered run computes for many
    // seconds in this (unoptimised) test build.
    let combined = [
        "--sync-wait-ms",
        "100",
        "--nightly-model",
        "combined",
        "--no-scheduler",
    ];
    let mut server = Server::start(&db, &token, &combined).await;
    let (_, stored_id) = server
        .nightly_computing(&json!({"date": "2002-03-13"}))
        .await;
    server.kill9();
    let server = Server::start(&db, &token, &combined).await;
    let path = format!("/api/v1/jobs/{stored_id}");
    let t0 = Instant::now();
    loop {
        let job = server.get(&path).await;
        if job["trigger"] == "recovery" && job["status"] == "running" {
            break;
        }
        assert!(
            t0.elapsed().as_secs_f64() < START_JOB_WITHIN_S,
            "never recovered: {job}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let anonymous = server
        .client
        .delete(format!("{}{path}", server.base))
        .send()
        .await
        .unwrap();
    assert_eq!(anonymous.status(), StatusCode::UNAUTHORIZED);
    let (status, _, answer) = server.send(reqwest::Method::DELETE, &path, None).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert_eq!(answer["id"], stored_id, "{answer}");
    let job = server
        .poll(&path, STOP_WITHIN_S + 5.0, |j| j["status"] != "running")
        .await;
    assert_eq!(job["status"], "cancelled", "{job}");
    let reason = job["error"].as_str().unwrap_or("");
    assert!(reason.starts_with("cancelled during"), "{job}");

    // ended: 409 job_finished
    let (status, _, answer) = server.send(reqwest::Method::DELETE, &path, None).await;
    assert_eq!(status, StatusCode::CONFLICT, "{answer}");
    assert_eq!(answer["error"]["code"], "job_finished", "{answer}");

    // run by another process (a live one of another host, within its lease): 409
    let store = spinaxis::store::Store::open(&db).await.unwrap();
    let claim = store
        .claim_job(
            "nightly",
            "2002-03-12".parse().unwrap(),
            "cli",
            false,
            &spinaxis::store::jobs::Lease {
                owner: "some-other-host:1:1:0".into(),
                lease_s: 3600,
            },
            None,
            None,
        )
        .await
        .unwrap();
    let spinaxis::store::jobs::Claim::Claimed(elsewhere) = claim else {
        panic!("{claim:?}")
    };
    store.close().await;
    let (status, _, answer) = server
        .send(
            reqwest::Method::DELETE,
            &format!("/api/v1/jobs/{}", elsewhere.id),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::CONFLICT, "{answer}");
    assert_eq!(answer["error"]["code"], "job_elsewhere", "{answer}");
    let message = answer["error"]["message"].as_str().unwrap_or("");
    assert!(message.contains("some-other-host"), "{message}");

    // unknown: 404 naming the ids it takes
    let (status, _, answer) = server
        .send(reqwest::Method::DELETE, "/api/v1/jobs/987654", None)
        .await;
    assert_eq!(status, StatusCode::NOT_FOUND, "{answer}");
    let message = answer["error"]["message"].as_str().unwrap_or("");
    assert!(
        message.contains("runner job's id") && message.contains("nightly job's row"),
        "{message}"
    );
}

/// How long the server is watched while the lock is held: well past the busy timeout of
/// one write (10 s) would make the test slow; the wait of a start is minutes, so a server
/// that gave up would have exited within the busy timeout plus this (s).
const WATCHED_WHILE_LOCKED_S: u64 = 12;

/// A server started while another process holds the database's write lock: one whose
/// start has a migration to apply waits for the lock (it neither exits nor serves a
/// half-migrated database) and serves once the lock is released; one whose database
/// needs nothing written at start serves at once, the lock still held.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_server_started_beside_another_processs_write_lock_waits_for_it_or_serves_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("ops.db");
    // the database an older spinaxis left: every migration but the last
    let last = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/migrations"))
        .expect("migrations/")
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            name.split('_').next()?.parse::<i64>().ok()
        })
        .max()
        .expect("migrations");
    let pool = sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(
            sqlx::sqlite::SqliteConnectOptions::new()
                .filename(&db)
                .create_if_missing(true)
                .journal_mode(sqlx::sqlite::SqliteJournalMode::Wal),
        )
        .await
        .unwrap();
    spinaxis::store::migrator_before(last)
        .await
        .unwrap()
        .run(&pool)
        .await
        .unwrap();
    pool.close().await;

    let holder = crate::support::lock::LockHolder::take(&db);
    let port = free_port();
    let base = format!("http://127.0.0.1:{port}");
    let mut child = spinaxis_command()
        .args(["serve", "--bind", &format!("127.0.0.1:{port}"), "--db"])
        .arg(&db)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spinaxis serve starts");
    // The port is bound before the store is opened, so a request queues unanswered
    // until the open is done.
    let client = reqwest::Client::builder()
        .timeout(Duration::from_millis(500))
        .build()
        .unwrap();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(WATCHED_WHILE_LOCKED_S) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the server exited while another process held the write lock"
        );
        assert!(
            client.get(format!("{base}/health")).send().await.is_err(),
            "the server answered before its migration was applied"
        );
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    holder.release();
    let t1 = Instant::now();
    loop {
        if let Ok(r) = client.get(format!("{base}/health")).send().await
            && r.status() == StatusCode::OK
        {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "the server exited");
        assert!(
            t1.elapsed().as_secs_f64() < START_TIMEOUT_S,
            "the server did not start once the lock was released"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let _ = child.kill();
    let _ = child.wait();

    // The database is migrated and has decided about the bundled data: a restart while
    // another process holds the lock writes nothing and serves at once.
    let token = operator_token(&db);
    let holder = crate::support::lock::LockHolder::take(&db);
    let server = Server::start(&db, &token, &[]).await;
    let satellites = server.get("/api/v1/satellites").await;
    assert!(
        satellites.to_string().contains("SCD1"),
        "the bundled satellites are served: {satellites}"
    );
    holder.release();
}
