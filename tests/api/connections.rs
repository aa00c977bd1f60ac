//! The server's connections: a client that never finishes its request headers is cut
//! after the header-read limit, and holds a shutdown no longer than the grace.

use std::time::{Duration, Instant};

use reqwest::StatusCode;
use spinaxis::api::ConnectionLimits;
use spinaxis::config::Settings;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use crate::support::server::{start_with_limits, temp_db};

/// The header-read limit of these tests' servers (the service's is 10 s).
const HEADER_READ_LIMIT: Duration = Duration::from_millis(600);
/// The shutdown grace of these tests' servers (the service's is 8 s).
const GRACE: Duration = Duration::from_millis(800);
/// Slack for a loaded machine on top of a limit.
const SLACK: Duration = Duration::from_secs(3);

/// A client that sent the first lines of a request and never the blank line ending its
/// headers.
async fn partial_header_client(base: &str) -> TcpStream {
    let addr = base.trim_start_matches("http://");
    let mut s = TcpStream::connect(addr).await.expect("connect");
    s.write_all(b"GET /health HTTP/1.1\r\nHost: x\r\n")
        .await
        .expect("write");
    s
}

/// Waits until the server closes `s` (end of stream or reset), at most `within`;
/// returns how long it took, `None` when still open.
async fn closed_within(s: &mut TcpStream, within: Duration) -> Option<Duration> {
    let started = Instant::now();
    let mut buf = [0u8; 512];
    loop {
        match tokio::time::timeout_at((started + within).into(), s.read(&mut buf)).await {
            Err(_) => return None,
            Ok(Ok(0)) | Ok(Err(_)) => return Some(started.elapsed()),
            // A response (408 or nothing) before the close is fine.
            Ok(Ok(_)) => continue,
        }
    }
}

fn limits() -> ConnectionLimits {
    ConnectionLimits {
        header_read_timeout: HEADER_READ_LIMIT,
        shutdown_grace: GRACE,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_never_finishes_its_headers_is_cut_after_the_header_read_limit() {
    let (_dir, db) = temp_db();
    let srv = start_with_limits(Settings::for_db(db), None, limits()).await;
    let mut slow = partial_header_client(&srv.base).await;
    let took = closed_within(&mut slow, HEADER_READ_LIMIT + SLACK).await;
    assert!(
        took.is_some_and(|t| t >= HEADER_READ_LIMIT / 2),
        "a partial header held its connection: {took:?}"
    );
    // The server answers others meanwhile and after.
    assert_eq!(srv.get("/health").await.0, StatusCode::OK);
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_shutdown_with_a_client_stuck_in_its_headers_ends_within_the_grace() {
    let (_dir, db) = temp_db();
    // A header-read limit longer than the test: only the grace can end the connection.
    let srv = start_with_limits(
        Settings::for_db(db),
        None,
        ConnectionLimits {
            header_read_timeout: Duration::from_secs(600),
            shutdown_grace: GRACE,
        },
    )
    .await;
    let mut slow = partial_header_client(&srv.base).await;
    // Let the server accept it before the shutdown.
    assert_eq!(srv.get("/health").await.0, StatusCode::OK);
    let started = Instant::now();
    tokio::time::timeout(GRACE + SLACK, srv.stop())
        .await
        .expect("the shutdown waited for a client stuck in its headers");
    let took = started.elapsed();
    assert!(took < GRACE + SLACK, "shutdown took {took:?}");
    assert!(
        closed_within(&mut slow, SLACK).await.is_some(),
        "the stuck connection is closed by the shutdown"
    );
}
