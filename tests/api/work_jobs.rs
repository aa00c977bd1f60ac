//! Long computations as jobs on the real server, around the satellites and the nightly
//! dates they are for: deleting a satellite cancels its jobs, and a duplicate nightly
//! `POST` is answered at once while the slots of long computations are taken.

use std::time::{Duration, Instant};

use reqwest::{Method, StatusCode};
use serde_json::{Value, json};
use spinaxis::store::Role;
use spinaxis::store::jobs::{Claim, JobStatus, Lease};

use crate::support::dates::date;
use crate::support::server::{TestServer, fresh};

/// Longest wait for a job to get to a state (s): generous, the machine may be busy.
const STATE_WITHIN_S: f64 = 120.0;

/// A simulation of a day at a tight tolerance: it computes far longer than any test.
fn long_simulation() -> Value {
    json!({"duration_s": 86_400.0, "output_step_s": 600.0, "torque": "both", "rtol": 1e-12})
}

/// A server over the bundled satellites that answers every job with 202 at once, without
/// its scheduler.
async fn server() -> TestServer {
    fresh(|s| {
        s.sync_wait_ms = 0;
        s.jobs.scheduler_enabled = false;
    })
    .await
}

/// Polls job `id` until `done(job)`, at most [`STATE_WITHIN_S`].
async fn poll(srv: &TestServer, id: &str, done: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let (status, job) = srv.get(&format!("/api/v1/jobs/{id}")).await;
        assert_eq!(status, StatusCode::OK, "{job}");
        if done(&job) {
            return job;
        }
        assert!(
            t0.elapsed().as_secs_f64() < STATE_WITHIN_S,
            "job {id} did not get there in {STATE_WITHIN_S} s: {job}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Starts a long simulation of `sat` (202) and returns its job id.
async fn simulation(srv: &TestServer, op: &str, sat: &str) -> String {
    let (status, job) = srv
        .send(
            Method::POST,
            &format!("/api/v1/satellites/{sat}/simulations"),
            Some(op),
            Some(long_simulation()),
        )
        .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{job}");
    job["id"].as_str().unwrap().to_owned()
}

/// Cancels job `id` and waits until it has stopped.
async fn cancel(srv: &TestServer, op: &str, id: &str) {
    let (status, job) = srv
        .send(
            Method::DELETE,
            &format!("/api/v1/jobs/{id}"),
            Some(op),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{job}");
    poll(srv, id, |j| j["state"] == "cancelled").await;
}

/// `DELETE /satellites/{name}` cancels the satellite's queued and running jobs, which end
/// `cancelled` saying the satellite was deleted (the job and its result); another
/// satellite's job runs on, and the satellite can be created again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn deleting_a_satellite_cancels_its_jobs_which_say_so() {
    let srv = server().await;
    let admin = srv.token("deleting-admin", Role::Admin).await;
    let op = srv.token("deleting-operator", Role::Operator).await;
    let (status, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    assert_eq!(status, StatusCode::OK, "{scd1}");
    // SCD1's job and SCD2's take both slots; SCD1's second job is queued behind them
    let running = simulation(&srv, &op, "SCD1").await;
    let other = simulation(&srv, &op, "SCD2").await;
    for id in [&running, &other] {
        poll(&srv, id, |j| j["state"] == "running").await;
    }
    let queued = simulation(&srv, &op, "SCD1").await;
    assert_eq!(
        srv.get(&format!("/api/v1/jobs/{queued}")).await.1["state"],
        "queued"
    );

    let (status, body) = srv
        .send(
            Method::DELETE,
            "/api/v1/satellites/SCD1?cascade=true",
            Some(&admin),
            None,
        )
        .await;
    assert_eq!(status, StatusCode::NO_CONTENT, "{body}");
    for id in [&running, &queued] {
        let job = poll(&srv, id, |j| {
            j["state"] != "queued" && j["state"] != "running"
        })
        .await;
        assert_eq!(job["state"], "cancelled", "{job}");
        assert_eq!(job["error"]["code"], "satellite_deleted", "{job}");
        let message = job["error"]["message"].as_str().unwrap_or("");
        assert!(
            message.contains("satellite 'SCD1' was deleted"),
            "{message}"
        );
        let (status, result) = srv.get(&format!("/api/v1/jobs/{id}/result")).await;
        assert_eq!(status, StatusCode::CONFLICT, "{result}");
        assert_eq!(result["error"]["code"], "job_cancelled", "{result}");
        let message = result["error"]["message"].as_str().unwrap_or("");
        assert!(
            message.contains("satellite 'SCD1' was deleted"),
            "{message}"
        );
    }
    assert_eq!(
        srv.get(&format!("/api/v1/jobs/{other}")).await.1["state"],
        "running"
    );

    // created again under its name: it starts without the deleted one's runs
    let (status, created) = srv
        .send(Method::POST, "/api/v1/satellites", Some(&admin), Some(scd1))
        .await;
    assert_eq!(status, StatusCode::CREATED, "{created}");
    let (status, runs) = srv.get("/api/v1/satellites/SCD1/runs").await;
    assert_eq!((status, runs), (StatusCode::OK, json!([])));
    cancel(&srv, &op, &other).await;
    srv.stop().await;
}

/// A satellite created under the name of one deleted while a job of it still computes
/// (deleted by another process, which could not cancel this server's job) first ends
/// that job: it answers once the job has stopped, `cancelled` saying the satellite was
/// deleted, so that nothing computed from the deleted one's records is stored into it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_satellite_created_again_first_ends_the_jobs_of_the_deleted_one() {
    let srv = server().await;
    let admin = srv.token("recreating-admin", Role::Admin).await;
    let op = srv.token("recreating-operator", Role::Operator).await;
    let (_, scd1) = srv.get("/api/v1/satellites/SCD1").await;
    let job = simulation(&srv, &op, "SCD1").await;
    poll(&srv, &job, |j| j["state"] == "running").await;
    srv.store.delete_satellite("SCD1", true).await.unwrap();
    assert_eq!(
        srv.get(&format!("/api/v1/jobs/{job}")).await.1["state"],
        "running"
    );

    let (status, created) = srv
        .send(Method::POST, "/api/v1/satellites", Some(&admin), Some(scd1))
        .await;
    assert_eq!(status, StatusCode::CREATED, "{created}");
    let (_, ended) = srv.get(&format!("/api/v1/jobs/{job}")).await;
    assert_eq!(ended["state"], "cancelled", "{ended}");
    assert_eq!(ended["error"]["code"], "satellite_deleted", "{ended}");
    srv.stop().await;
}

/// A nightly `POST` starts at once in the nightly slot while both shared slots of long
/// computations are taken by simulations; one for a date whose job is running (in this
/// server, in another live process within its lease), queued in this server (behind that
/// night), or already succeeded is answered at once — 409 `job_running`, 200 with the
/// job; a first `POST` for a date and a forced one for a succeeded date still become
/// jobs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nightly_post_starts_at_once_and_a_duplicate_is_answered_at_once_while_the_slots_are_taken()
 {
    // Filter nights: the first one computes long enough to hold the nightly slot.
    let srv = fresh(|s| {
        s.sync_wait_ms = 0;
        s.jobs.scheduler_enabled = false;
        s.jobs.config.model = spinaxis::model::ModelKind::Filter;
    })
    .await;
    let op = srv.token("nightly-operator", Role::Operator).await;
    let sims = [
        simulation(&srv, &op, "SCD1").await,
        simulation(&srv, &op, "SCD2").await,
    ];
    for id in &sims {
        poll(&srv, id, |j| j["state"] == "running").await;
    }
    let post = |body: Value| {
        let srv = &srv;
        let op = op.clone();
        async move {
            srv.send(Method::POST, "/api/v1/jobs/nightly", Some(&op), Some(body))
                .await
        }
    };

    // The shared slots are full, yet a night starts at once in its own slot.
    let (status, night) = post(json!({"date": "2002-03-13"})).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{night}");
    let night = night["id"].as_str().unwrap().to_owned();
    poll(&srv, &night, |j| j["state"] == "running").await;
    for id in &sims {
        let (_, job) = srv.get(&format!("/api/v1/jobs/{id}")).await;
        assert_eq!(job["state"], "running", "{job}");
    }

    // queued in this server (behind the running night): a duplicate, forced or not,
    // names it
    let (status, first) = post(json!({"date": "2002-03-17"})).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{first}");
    assert_eq!(first["state"], "queued", "{first}");
    let queued = first["id"].as_str().unwrap().to_owned();
    for force in [false, true] {
        let (status, answer) = post(json!({"date": "2002-03-17", "force": force})).await;
        assert_eq!(status, StatusCode::CONFLICT, "force {force}: {answer}");
        assert_eq!(answer["error"]["code"], "job_running", "{answer}");
        let message = answer["error"]["message"].as_str().unwrap_or("");
        assert!(message.contains("queued in this server"), "{message}");
        assert!(
            message.contains(&format!("/api/v1/jobs/{queued}")),
            "{message}"
        );
    }

    // running within its lease, here or in another process: 409 at once, forced or not
    for (day, owner, where_) in [
        (
            "2002-03-14",
            spinaxis::jobs::instance::current(),
            "in this server",
        ),
        ("2002-03-15", "another-host:1:1:0", "in another process"),
    ] {
        let lease = Lease {
            owner: owner.into(),
            lease_s: 3600,
        };
        let Claim::Claimed(job) = srv
            .store
            .claim_job("nightly", date(day), "cli", false, &lease, None, None)
            .await
            .unwrap()
        else {
            panic!("not claimed");
        };
        for force in [false, true] {
            let (status, answer) = post(json!({"date": day, "force": force})).await;
            assert_eq!(
                status,
                StatusCode::CONFLICT,
                "{day} force {force}: {answer}"
            );
            assert_eq!(answer["error"]["code"], "job_running", "{answer}");
            let message = answer["error"]["message"].as_str().unwrap_or("");
            assert!(message.contains(where_), "{message}");
            assert!(
                message.contains(&format!("/api/v1/jobs/{}", job.id)),
                "{message}"
            );
        }
    }

    // already succeeded: 200 with the job at once; forced, it becomes a job as before
    let lease = Lease {
        owner: spinaxis::jobs::instance::current().into(),
        lease_s: 3600,
    };
    let Claim::Claimed(done) = srv
        .store
        .claim_job(
            "nightly",
            date("2002-03-16"),
            "cli",
            false,
            &lease,
            None,
            None,
        )
        .await
        .unwrap()
    else {
        panic!("not claimed");
    };
    // (an outcome for every active satellite: the night is done)
    let every_outcome = json!({"satellites": [
        {"satellite": "SCD1", "status": "stale"},
        {"satellite": "SCD2", "status": "succeeded"}
    ]});
    srv.store
        .finish_job(done.id, JobStatus::Succeeded, None, &every_outcome)
        .await
        .unwrap();
    let (status, answer) = post(json!({"date": "2002-03-16"})).await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert_eq!(answer["id"].as_i64(), Some(done.id), "{answer}");
    let (status, forced) = post(json!({"date": "2002-03-16", "force": true})).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{forced}");

    for id in [
        queued.as_str(),
        forced["id"].as_str().unwrap(),
        night.as_str(),
    ]
    .into_iter()
    .chain(sims.iter().map(String::as_str))
    {
        cancel(&srv, &op, id).await;
    }
    srv.stop().await;
}

/// How soon a filter prediction stops once cancelled (s): the README's second, with a
/// margin for a busy machine; propagating the gap below takes far longer.
const GAP_CANCELLED_WITHIN_S: f64 = 5.0;

/// A filter prediction whose records have a gap of ten years (1990-01-01/02, then
/// 2000-01-01…04): its passes propagate the gap day by day, and a cancel stops them
/// within [`GAP_CANCELLED_WITHIN_S`], after its progress has moved.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_filter_prediction_across_a_gap_of_years_is_cancelled_promptly() {
    let srv = server().await;
    let admin = srv.token("gap-admin", Role::Admin).await;
    let op = srv.token("gap-operator", Role::Operator).await;
    let (_, mut sat) = srv.get("/api/v1/satellites/SCD1").await;
    sat["name"] = json!("GAP");
    sat["norad_id"] = json!(null);
    sat["international_designator"] = json!(null);
    let (status, created) = srv
        .send(Method::POST, "/api/v1/satellites", Some(&admin), Some(sat))
        .await;
    assert_eq!(status, StatusCode::CREATED, "{created}");
    let mut csv = String::from("date,alpha_deg,delta_deg,w_rpm\n");
    for day in [
        "1990-01-01",
        "1990-01-02",
        "2000-01-01",
        "2000-01-02",
        "2000-01-03",
        "2000-01-04",
    ] {
        csv.push_str(&format!("{day},280.0,-80.0,35.0\n"));
    }
    let (status, imported) = srv
        .raw(
            Method::POST,
            "/api/v1/satellites/GAP/records",
            &op,
            Some("text/csv"),
            csv,
        )
        .await;
    assert!(status.is_success(), "{status} {imported}");
    let (status, job) = srv
        .send(
            Method::POST,
            "/api/v1/satellites/GAP/predictions",
            Some(&op),
            Some(json!({"mode": "daily_update", "model": "filter", "from": "2000-01-02", "to": "2000-01-04"})),
        )
        .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{job}");
    let id = job["id"].as_str().unwrap().to_owned();
    // Inside the gap: running, and its progress moves.
    let job = poll(&srv, &id, |j| {
        j["state"] != "queued"
            && (j["state"] != "running" || j["progress"]["fraction"].as_f64() > Some(0.0))
    })
    .await;
    assert_eq!(job["state"], "running", "{job}");
    let t0 = Instant::now();
    cancel(&srv, &op, &id).await;
    let took = t0.elapsed().as_secs_f64();
    assert!(
        took < GAP_CANCELLED_WITHIN_S,
        "cancelled after {took:.1} s, not within {GAP_CANCELLED_WITHIN_S} s"
    );
}

/// A nightly `POST` refused as the duplicate of a night queued in this server names the
/// job to poll; that job stays to be polled after its own request was answered within the
/// wait (a job answered at once is otherwise not kept).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_job_a_duplicate_nightly_post_is_told_to_poll_is_there_when_it_ends() {
    // Filter nights: the first computes long enough for the next to queue behind it.
    let srv = fresh(|s| {
        s.sync_wait_ms = 600_000;
        s.request_timeout_s = 600;
        s.jobs.scheduler_enabled = false;
        s.jobs.config.model = spinaxis::model::ModelKind::Filter;
    })
    .await;
    let op = srv.token("nightly-operator", Role::Operator).await;
    let post = |date: &'static str| {
        let (srv, op) = (&srv, op.clone());
        async move {
            srv.send(
                Method::POST,
                "/api/v1/jobs/nightly",
                Some(&op),
                Some(json!({ "date": date })),
            )
            .await
        }
    };
    let queued_twice = async {
        // once the first night's row is running, the next night twice: one queues behind
        // it, the other is its duplicate
        let t0 = Instant::now();
        loop {
            let (_, jobs) = srv.get("/api/v1/jobs").await;
            if jobs
                .as_array()
                .is_some_and(|j| j.iter().any(|j| j["status"] == "running"))
            {
                break;
            }
            assert!(t0.elapsed().as_secs_f64() < STATE_WITHIN_S, "{jobs}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let twice = tokio::join!(post("2002-03-14"), post("2002-03-14"));
        [twice.0, twice.1]
    };
    let (first, next) = tokio::join!(post("2002-03-13"), queued_twice);
    assert_eq!(first.0, StatusCode::CREATED, "{}", first.1);
    let (ran, refused): (Vec<_>, Vec<_>) = next.into_iter().partition(|(s, _)| s.is_success());
    assert_eq!((ran.len(), refused.len()), (1, 1), "{ran:?} {refused:?}");
    let (job, refused) = (&ran[0].1, &refused[0].1);
    assert_eq!(refused["error"]["code"], "job_running", "{refused}");
    let message = refused["error"]["message"].as_str().unwrap_or("");
    assert!(message.contains("queued in this server"), "{message}");
    let link = message
        .split("poll ")
        .nth(1)
        .unwrap_or_else(|| panic!("no job to poll in {message:?}"))
        .trim();
    let (status, polled) = srv.get(link).await;
    assert_eq!(status, StatusCode::OK, "{link}: {polled}");
    assert_eq!(polled["state"], "succeeded", "{polled}");
    // 200 with the body its own request had
    let (status, result) = srv.get(&format!("{link}/result")).await;
    assert_eq!(status, StatusCode::OK, "{result}");
    assert_eq!(result["id"], job["id"], "{result}");
    srv.stop().await;
}

/// A prediction answered with its job (202) stores a run that names that job, the link a
/// start's recovery follows when the process was killed before the job's end was stored;
/// the job's result is that run.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_prediction_job_stores_a_run_that_names_the_job() {
    let srv = server().await;
    let op = srv.token("ops", Role::Operator).await;
    let (status, job) = srv
        .send(
            Method::POST,
            "/api/v1/satellites/SCD2/predictions",
            Some(&op),
            Some(json!({"mode": "daily_update", "model": "persistence",
                        "from": "2002-03-01", "to": "2002-03-05", "horizon_days": 1})),
        )
        .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{job}");
    let id = job["id"].as_str().unwrap().to_owned();
    poll(&srv, &id, |j| j["state"] == "succeeded").await;
    let (status, result) = srv.get(&format!("/api/v1/jobs/{id}/result")).await;
    assert_eq!(status, StatusCode::OK, "{result}");
    let run_id = result["id"].as_i64().expect("the run's id");
    assert_eq!(srv.store.run_of_work_job(&id).await.unwrap(), Some(run_id));
}
