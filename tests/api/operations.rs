//! Running `spinaxis serve` as a service: what a start checks before it touches the
//! database, the settings it refuses, and what its logs say (who wrote, why a night
//! failed, plain text for a file or the journal, one line per shutdown).

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use spinaxis::store::{Role, Store};

use crate::support::bin::{spinaxis, spinaxis_command, stdout};
use crate::support::server::{fresh, start, temp_db};

/// How long a start that must be refused may take before it counts as accepted.
const REFUSED_WITHIN: Duration = Duration::from_secs(60);
/// How long a start may take to serve, and a stop to end.
const STARTS_WITHIN: Duration = Duration::from_secs(120);

/// The migrations this binary knows (one file each in `migrations/`).
fn known_migrations() -> i64 {
    std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/migrations"))
        .expect("migrations dir")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".sql"))
        })
        .count() as i64
}

/// `spinaxis serve` with `args`, its outputs piped.
fn spawn_serve(args: &[&str]) -> Child {
    spinaxis_command()
        .arg("serve")
        .args(args)
        .env_remove("RUST_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spinaxis serve starts")
}

/// Runs `spinaxis serve` with `args`, which must exit (refused) within
/// [`REFUSED_WITHIN`]: its standard error. A server still running is killed and fails
/// the test.
fn serve_refused(args: &[&str]) -> String {
    let mut child = spawn_serve(args);
    let started = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut err = String::new();
            child
                .stderr
                .take()
                .expect("stderr")
                .read_to_string(&mut err)
                .expect("stderr read");
            assert!(!status.success(), "serve {args:?} exited 0: {err}");
            return err;
        }
        if started.elapsed() > REFUSED_WITHIN {
            let _ = child.kill();
            let _ = child.wait();
            panic!("serve {args:?} was not refused: it ran on");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn arg(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// Reads the database from another process with Python's `sqlite3` module (CPython's
/// standard library; the test command's Python), which closes it as any SQLite client
/// does: the last connection of a database to close checkpoints and deletes its WAL when
/// no other connection holds a lock on the file.
fn another_process_reads(db: &Path) -> i64 {
    let out = std::process::Command::new("python3")
        .args([
            "-c",
            "import sqlite3, sys\n\
             c = sqlite3.connect(sys.argv[1])\n\
             print(c.execute('SELECT count(*) FROM records').fetchone()[0])\n\
             c.close()",
            arg(db),
        ])
        .output()
        .expect("python3 runs (the test command installs the Python test tools)");
    assert!(out.status.success(), "{out:?}");
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .expect("a count")
}

/// SQLite's locks belong to the process, and closing any descriptor of the database
/// file releases them all (https://sqlite.org/howtocorrupt.html §2.2). `/health` checks
/// the file's header: were it to open and close the file, the server's connections would
/// be left unlocked, and the next client of another process to close the database would
/// take the lock they no longer hold, checkpoint and delete the live WAL: the server's
/// later writes would go to an orphaned file and be lost.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_checks_leave_the_servers_locks_and_another_process_loses_none_of_its_writes() {
    let (_dir, db) = temp_db();
    let srv = start(&db).await;
    let op = srv.token("ops", Role::Operator).await;
    let wal = db.with_extension("db-wal");
    for _ in 0..3 {
        assert_eq!(srv.get("/health").await.0, StatusCode::OK);
    }
    let before = another_process_reads(&db);
    assert!(
        wal.exists(),
        "another process's close deleted the server's live WAL"
    );
    let (status, v) = srv
        .post_csv(
            "/api/v1/satellites/SCD1/records",
            &op,
            "date,alpha_deg,delta_deg,w_rpm\n1993-09-02,277.20,77.80,85.30\n",
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{v}");
    assert_eq!(srv.get("/health").await.0, StatusCode::OK);
    assert_eq!(
        another_process_reads(&db),
        before + 1,
        "the server's write is not seen"
    );
    srv.stop().await;
    // after the server's end, its write is in the database
    let out = spinaxis(&["records", "list", "--satellite", "SCD1", "--db", arg(&db)]);
    assert!(out.status.success(), "{out:?}");
    assert!(stdout(&out).contains("1993-09-02"), "{}", stdout(&out));
}

#[test]
fn a_start_on_a_port_in_use_leaves_the_database_untouched() {
    let (dir, db) = temp_db();
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let bind = taken.local_addr().expect("addr").to_string();
    let products = dir.path().join("products");
    let err = serve_refused(&[
        "--db",
        arg(&db),
        "--bind",
        &bind,
        "--products-dir",
        arg(&products),
        "--no-scheduler",
    ]);
    assert!(err.contains(&format!("binding {bind}")), "{err}");
    assert!(!db.exists(), "a refused start created {}", db.display());
}

#[test]
fn a_start_logs_the_migrations_it_applied_in_plain_text_and_its_shutdown_once() {
    let (dir, db) = temp_db();
    let products = dir.path().join("products");
    let mut child = spawn_serve(&[
        "--db",
        arg(&db),
        "--bind",
        "127.0.0.1:0",
        "--products-dir",
        arg(&products),
        "--no-bundled",
        "--log-format",
        "text",
    ]);
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut lines = Vec::new();
    let started = Instant::now();
    while !lines
        .iter()
        .any(|l: &String| l.contains("spinaxis serving"))
    {
        let left = STARTS_WITHIN.saturating_sub(started.elapsed());
        match rx.recv_timeout(left) {
            Ok(line) => lines.push(line),
            Err(_) => {
                let _ = child.kill();
                panic!("serve did not start: {lines:#?}");
            }
        }
    }
    let term = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(term.success());
    let status = child.wait().expect("serve ends");
    reader.join().expect("reader");
    lines.extend(rx.try_iter());
    let log = lines.join("\n");
    assert!(status.success(), "{log}");
    let known = known_migrations();
    assert!(
        log.contains(&format!("applied migrations 1–{known}")),
        "{log}"
    );
    assert!(
        !log.contains('\u{1b}'),
        "colour codes in a piped log: {log}"
    );
    assert_eq!(log.matches("shutdown signal received").count(), 1, "{log}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_database_of_a_newer_spinaxis_is_refused_with_its_schema_named() {
    let (_dir, db) = temp_db();
    let store = Store::open(&db).await.expect("open");
    let known = known_migrations();
    store.close().await;
    let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", db.display()))
        .await
        .expect("sqlite");
    sqlx::query(
        "INSERT INTO _sqlx_migrations (version, description, success, checksum, execution_time) \
         VALUES (?, 'from a newer spinaxis', 1, x'00', 1)",
    )
    .bind(known + 1)
    .execute(&pool)
    .await
    .expect("insert");
    pool.close().await;
    let err = Store::open(&db).await.expect_err("refused").to_string();
    assert!(
        err.contains(&format!(
            "written by a newer spinaxis (schema {}, this one knows {known}): run that version or restore a backup",
            known + 1
        )),
        "{err}"
    );
}

/// Another application's SQLite file at `db`: one table `foo`, no migrations; the pool
/// that made it is returned open.
async fn another_applications_database(db: &std::path::Path) -> sqlx::SqlitePool {
    let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}?mode=rwc", db.display()))
        .await
        .expect("sqlite");
    sqlx::query("CREATE TABLE foo (x INTEGER)")
        .execute(&pool)
        .await
        .expect("create");
    pool
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn another_applications_database_is_refused_and_left_as_it_was() {
    let (_dir, db) = temp_db();
    let pool = another_applications_database(&db).await;
    let before = std::fs::read(&db).expect("read the file");
    let err = Store::open(&db).await.expect_err("refused").to_string();
    assert!(
        err.contains("not a spinaxis database: it has tables (foo) and no migrations"),
        "{err}"
    );
    // not a byte of it changed: in particular its header still says a rollback journal
    // (bytes 18 and 19 are 1, 2 in WAL mode)
    let after = std::fs::read(&db).expect("read the file");
    assert_eq!(&after[18..20], [1, 1], "file format version bytes");
    assert!(after == before, "the refused file was written to");
    let journal_mode: String = sqlx::query_scalar("PRAGMA journal_mode")
        .fetch_one(&pool)
        .await
        .expect("journal mode");
    assert_eq!(journal_mode, "delete");
    let tables: Vec<String> =
        sqlx::query_scalar("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")
            .fetch_all(&pool)
            .await
            .expect("tables");
    assert_eq!(tables, ["foo"]);
    pool.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn db_check_of_another_applications_database_says_it_is_not_spinaxis() {
    let (_dir, db) = temp_db();
    another_applications_database(&db).await.close().await;
    let before = std::fs::read(&db).expect("read the file");
    let out = spinaxis_command()
        .args(["db", "check", "--db", arg(&db)])
        .output()
        .expect("db check runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "db check exited 0");
    assert!(
        err.contains("not a spinaxis database: it has tables (foo) and no migrations"),
        "{err}"
    );
    assert!(!err.contains("no such table"), "{err}");
    assert!(std::fs::read(&db).expect("read the file") == before);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_database_in_a_missing_folder_is_refused_naming_the_path_and_the_folder() {
    let (dir, _) = temp_db();
    let folder = dir.path().join("no-such-folder");
    let db = folder.join("spinaxis.db");
    let said = format!(
        "database {}: its folder {} does not exist",
        db.display(),
        folder.display()
    );
    let err = Store::open(&db).await.expect_err("refused");
    assert!(
        matches!(err, spinaxis::store::StoreError::FolderMissing { .. }),
        "{err:?}"
    );
    assert_eq!(err.to_string(), said);

    let products = dir.path().join("products");
    let token = spinaxis_command()
        .args(["token", "create", "--name", "ops", "--role", "operator"])
        .args(["--db", arg(&db)])
        .output()
        .expect("token create runs");
    let nightly = spinaxis_command()
        .args([
            "nightly",
            "--db",
            arg(&db),
            "--products-dir",
            arg(&products),
        ])
        .args(["--satellite", "SCD1", "--date", "1993-09-02"])
        .output()
        .expect("nightly runs");
    for (command, out) in [("token create", token), ("nightly", nightly)] {
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{command} exited 0");
        assert!(err.contains(&said), "{command}: {err}");
    }
    let err = serve_refused(&[
        "--db",
        arg(&db),
        "--bind",
        "127.0.0.1:0",
        "--products-dir",
        arg(&products),
        "--no-scheduler",
    ]);
    assert!(err.contains(&said), "serve: {err}");
    assert!(
        !folder.exists(),
        "a refused start created {}",
        folder.display()
    );
}

#[test]
fn a_products_dir_that_is_a_file_stops_the_start_naming_the_setting() {
    let (dir, db) = temp_db();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a folder").expect("write");
    let err = serve_refused(&[
        "--db",
        arg(&db),
        "--bind",
        "127.0.0.1:0",
        "--products-dir",
        arg(&file),
        "--no-scheduler",
    ]);
    assert!(
        err.contains(&format!("products-dir = {}", file.display())),
        "{err}"
    );
    assert!(!db.exists(), "a refused start created {}", db.display());
    // the nightly command refuses it as well, before its night
    let nightly = spinaxis_command()
        .args(["nightly", "--db", arg(&db), "--products-dir", arg(&file)])
        .args(["--satellite", "SCD1", "--date", "1993-09-02"])
        .output()
        .expect("nightly runs");
    let err = String::from_utf8_lossy(&nightly.stderr);
    assert!(!nightly.status.success());
    assert!(
        err.contains(&format!("products-dir = {}", file.display())),
        "{err}"
    );
}

#[test]
fn a_sync_wait_as_long_as_the_request_time_limit_is_refused_naming_both() {
    let (dir, db) = temp_db();
    let products = dir.path().join("products");
    let err = serve_refused(&[
        "--db",
        arg(&db),
        "--bind",
        "127.0.0.1:0",
        "--products-dir",
        arg(&products),
        "--no-scheduler",
        "--sync-wait-ms",
        "5000",
        "--request-timeout-s",
        "5",
    ]);
    assert!(
        err.contains("sync-wait-ms = 5000") && err.contains("request-timeout-s = 5"),
        "{err}"
    );
}

/// Log lines captured from the tracing events of the current thread.
#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl std::io::Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().expect("log buffer").extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Captured {
    /// Captures the current thread's events (a current-thread runtime's tasks) while
    /// the guard lives.
    fn install(&self) -> tracing::subscriber::DefaultGuard {
        let writer = self.clone();
        let subscriber = tracing_subscriber::fmt()
            .with_max_level(tracing::Level::INFO)
            .with_ansi(false)
            .with_writer(move || writer.clone())
            .finish();
        tracing::subscriber::set_default(subscriber)
    }

    fn text(&self) -> String {
        String::from_utf8_lossy(&self.0.lock().expect("log buffer")).into_owned()
    }
}

#[tokio::test(flavor = "current_thread")]
async fn a_writers_token_name_is_on_its_requests_log_lines_and_never_the_token() {
    let log = Captured::default();
    let _guard = log.install();
    let srv = fresh(|_| {}).await;
    let token = srv.token("chief-engineer", Role::Admin).await;
    let r = srv
        .client
        .get(srv.url("/api/v1/tokens"))
        .bearer_auth(&token)
        .send()
        .await
        .expect("request");
    assert_eq!(r.status(), StatusCode::OK);
    srv.stop().await;
    let text = log.text();
    let finished = text
        .lines()
        .find(|l| l.contains("/api/v1/tokens") && l.contains("finished processing request"))
        .unwrap_or_else(|| panic!("no request line: {text}"));
    assert!(finished.contains("token=chief-engineer"), "{finished}");
    assert!(!text.contains(&token), "the token itself was logged");
}

#[tokio::test(flavor = "current_thread")]
async fn a_night_whose_products_cannot_be_written_logs_the_satellites_cause_at_warn() {
    use spinaxis::jobs::runner::{NightlyConfig, NightlyRunner, Trigger};
    let (dir, db) = temp_db();
    let settings = spinaxis::config::Settings::for_db(db);
    let store = spinaxis::api::open_store(&settings).await.expect("store");
    let blocked = dir.path().join("a-file");
    std::fs::write(&blocked, "not a folder").expect("write");
    let runner = NightlyRunner::new(
        store.clone(),
        NightlyConfig {
            products_dir: Some(blocked.join("products")),
            model: spinaxis::model::ModelKind::Seed001,
            model_by_track_record: false,
            ..NightlyConfig::default()
        },
    );
    let log = Captured::default();
    let guard = log.install();
    let date = chrono::NaiveDate::from_ymd_opt(1993, 9, 2).expect("date");
    let _ = runner
        .run_one(date, "SCD1", Trigger::Cli, &spinaxis::work::Work::new())
        .await
        .expect("the night ran");
    drop(guard);
    store.close().await;
    let text = log.text();
    let warns: Vec<&str> = text.lines().filter(|l| l.contains(" WARN ")).collect();
    assert!(
        warns
            .iter()
            .any(|l| l.contains("satellite=SCD1") && l.contains("product files were not written")),
        "{text}"
    );
    assert!(
        warns
            .iter()
            .any(|l| l.contains("status=\"failed\"") || l.contains("status=failed")),
        "the job's end is not at WARN: {text}"
    );
}

#[cfg(unix)]
#[test]
fn a_dangling_temporary_link_in_a_products_folder_sends_nothing_outside_it() {
    use spinaxis::products::files::write_product_files;
    let dir = tempfile::tempdir().expect("tempdir");
    let root = dir.path().join("products");
    let folder = root.join("SCD1");
    let outside = dir.path().join("outside");
    std::fs::create_dir_all(&folder).expect("folder");
    std::fs::create_dir_all(&outside).expect("outside");
    // links named as a writer's temporary files, pointing at files not yet there
    for name in ["SCD1_1993-08-05.aem.tmp", "latest.aem.tmp"] {
        std::os::unix::fs::symlink(outside.join(name), folder.join(name)).expect("symlink");
    }
    write_product_files(&root, "SCD1", "SCD1_1993-08-05.aem", "aem", "text", true)
        .expect("written");
    assert!(
        std::fs::read_dir(&outside)
            .expect("outside")
            .next()
            .is_none(),
        "a product went outside the products folder"
    );
    let mut names: Vec<String> = std::fs::read_dir(&folder)
        .expect("folder")
        .map(|f| f.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["SCD1_1993-08-05.aem", "latest.aem"]);
    assert_eq!(
        std::fs::read_to_string(folder.join("latest.aem")).expect("latest"),
        "text"
    );
}

/// A routine 503 (the store busy) is not an ERROR line: the request's trace logs it at
/// WARN, and nothing of it is logged at ERROR (alerts on the log level stay quiet).
#[tokio::test(flavor = "current_thread")]
async fn a_store_busy_503_logs_no_error_line() {
    use sqlx::Connection;
    let log = Captured::default();
    let _guard = log.install();
    let srv =
        crate::support::server::fresh_with_busy_timeout(|_| {}, Some(Duration::from_millis(200)))
            .await;
    let op = srv.token("ops", Role::Operator).await;
    let mut holder = srv.hold_write_lock().await;
    let r = srv
        .client
        .put(srv.url("/api/v1/satellites/SCD1/records/1993-09-10"))
        .bearer_auth(&op)
        .json(&serde_json::json!({"date": "1993-09-10", "alpha_deg": 280.0, "delta_deg": -80.0, "w_rpm": 35.0}))
        .send()
        .await
        .expect("request");
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    sqlx::query("ROLLBACK")
        .execute(&mut holder)
        .await
        .expect("rollback");
    holder.close().await.expect("close");
    srv.stop().await;
    let text = log.text();
    let errors: Vec<&str> = text.lines().filter(|l| l.contains(" ERROR ")).collect();
    assert!(errors.is_empty(), "ERROR lines for a 503: {errors:?}");
    assert!(
        text.lines()
            .any(|l| l.contains(" WARN ") && l.contains("response failed")),
        "the 503 is still traced, at WARN: {text}"
    );
}

/// A database path that is a folder (a mistyped `--db`) is refused naming it, by every
/// way in: the store's opens and the commands, rather than SQLite's "disk I/O error".
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_database_path_that_is_a_folder_is_refused_naming_it() {
    let (dir, _) = temp_db();
    let folder = dir.path();
    for err in [
        Store::open(folder).await.expect_err("refused"),
        Store::open_read_only(folder).await.expect_err("refused"),
    ] {
        assert!(
            matches!(err, spinaxis::store::StoreError::NotAFile { .. }),
            "{err}"
        );
    }
    for args in [
        &["db", "check", "--db"][..],
        &["records", "list", "--satellite", "SCD1", "--db"][..],
        &[
            "predict",
            "--satellite",
            "SCD1",
            "--mode",
            "daily-update",
            "--db",
        ][..],
    ] {
        let out = spinaxis_command()
            .args(args)
            .arg(folder)
            .output()
            .expect("spinaxis runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} exited 0");
        assert!(
            err.contains(&format!(
                "{}: is a folder, not a database file",
                folder.display()
            )),
            "{args:?}: {err}"
        );
    }
}
