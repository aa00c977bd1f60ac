//! The jobs of the runner of long computations (`migrations/0007_work_jobs.sql`):
//! simulations, prediction runs, evaluations and nightly runs started over HTTP.
//!
//! A row is written when the job is accepted (`queued`) and at every change after it
//! (`running`, then its end with its result or error), each change one statement or one
//! `BEGIN IMMEDIATE` transaction, so a job is never half-written. Its owner is the process
//! running it (the same owner string as a nightly job's row) and its lease is extended
//! while it is queued or running; a job left queued or running by an owner that is gone
//! is marked failed at start-up by the caller (the store does not judge owners).
//!
//! **A job's input is not stored**: an interrupted job cannot be resumed, only reported
//! failed (its client submits it again), or succeeded when what it computed was stored
//! before its end was (a prediction's run names its job).
//!
//! Retention: finishing a job deletes, in the same transaction, the oldest finished jobs
//! beyond the number kept. A result body larger than the caller's cap is not stored
//! (`result_body` NULL, its size in `result_bytes`).

use serde::Serialize;
use utoipa::ToSchema;

use super::{Store, StoreError, StoreResult};

/// The columns of `work_jobs` read into a [`StoredWorkJob`].
macro_rules! work_job_columns {
    () => {
        "id, kind, satellite, state, created_at, started_at, finished_at, progress_fraction, progress_stage, \
         owner, error_status, error, result_status, result_content_type, result_bytes, result_body, \
         (lease_until IS NULL OR lease_until < strftime('%Y-%m-%dT%H:%M:%SZ', 'now')) AS lease_expired"
    };
}

/// Where a job of the runner is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobState {
    /// Waiting for a slot.
    Queued,
    /// Computing.
    Running,
    /// Done; the result is at `result`.
    Succeeded,
    /// Ended with an error (`error`), or interrupted by a stop of the service.
    Failed,
    /// Cancelled (by `DELETE`, a request timeout or a shutdown) before it ended.
    Cancelled,
}

impl JobState {
    /// The stored spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Succeeded => "succeeded",
            JobState::Failed => "failed",
            JobState::Cancelled => "cancelled",
        }
    }

    fn parse(s: &str) -> StoreResult<JobState> {
        match s {
            "queued" => Ok(JobState::Queued),
            "running" => Ok(JobState::Running),
            "succeeded" => Ok(JobState::Succeeded),
            "failed" => Ok(JobState::Failed),
            "cancelled" => Ok(JobState::Cancelled),
            other => Err(StoreError::Corrupt(format!("work job state '{other}'"))),
        }
    }

    /// Succeeded, failed or cancelled.
    pub fn is_finished(self) -> bool {
        matches!(
            self,
            JobState::Succeeded | JobState::Failed | JobState::Cancelled
        )
    }
}

/// A job as accepted.
#[derive(Debug, Clone)]
pub struct NewWorkJob<'a> {
    /// The API's id.
    pub id: &'a str,
    /// `simulation`, `prediction`, `evaluation`, `nightly`.
    pub kind: &'a str,
    /// The satellite it is for.
    pub satellite: Option<&'a str>,
    /// When it was accepted (RFC 3339 UTC, as the API shows it).
    pub created_at: &'a str,
    /// The process running it.
    pub owner: &'a str,
    /// Lease (s) from now.
    pub lease_s: i64,
}

/// A finished job's error: the HTTP status and the JSON of the error as the API shows it.
#[derive(Debug, Clone)]
pub struct StoredError<'a> {
    /// HTTP status (4xx or 5xx).
    pub status: u16,
    /// The error's JSON (`{"code": …, "message": …}`).
    pub json: &'a str,
}

/// A succeeded job's result.
#[derive(Debug, Clone)]
pub struct StoredResult<'a> {
    /// HTTP status its request would have answered (2xx).
    pub status: u16,
    /// Content type of the body.
    pub content_type: &'a str,
    /// Its size (bytes).
    pub bytes: usize,
    /// The body, `None` when it is larger than the cap of stored bodies.
    pub body: Option<&'a [u8]>,
}

/// The end of a job.
#[derive(Debug, Clone)]
pub struct WorkJobEnd<'a> {
    /// Succeeded, failed or cancelled.
    pub state: JobState,
    /// When it ended (RFC 3339 UTC).
    pub finished_at: &'a str,
    /// Progress fraction when it ended (0 ≤ f ≤ 1).
    pub progress_fraction: f64,
    /// Progress stage when it ended.
    pub progress_stage: &'a str,
    /// Its error (failed, cancelled).
    pub error: Option<StoredError<'a>>,
    /// Its result (succeeded).
    pub result: Option<StoredResult<'a>>,
}

/// A stored job.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredWorkJob {
    /// The API's id.
    pub id: String,
    /// Kind.
    pub kind: String,
    /// Satellite.
    pub satellite: Option<String>,
    /// Where it is.
    pub state: JobState,
    /// When it was accepted.
    pub created_at: String,
    /// When it started.
    pub started_at: Option<String>,
    /// When it ended.
    pub finished_at: Option<String>,
    /// Progress fraction last written.
    pub progress_fraction: f64,
    /// Progress stage last written.
    pub progress_stage: String,
    /// The process that ran it.
    pub owner: String,
    /// HTTP status of its error.
    pub error_status: Option<i64>,
    /// Its error's JSON.
    pub error: Option<String>,
    /// HTTP status of its result.
    pub result_status: Option<i64>,
    /// Content type of its result.
    pub result_content_type: Option<String>,
    /// Size of its result (bytes).
    pub result_bytes: Option<i64>,
    /// Its result's body (`None`: not stored, larger than the cap).
    pub result_body: Option<Vec<u8>>,
    /// Whether its lease has passed (or it has none).
    pub lease_expired: bool,
}

/// A `work_jobs` row as read by `work_job_columns!`.
#[derive(sqlx::FromRow)]
struct WorkJobRow {
    id: String,
    kind: String,
    satellite: Option<String>,
    state: String,
    created_at: String,
    started_at: Option<String>,
    finished_at: Option<String>,
    progress_fraction: f64,
    progress_stage: String,
    owner: String,
    error_status: Option<i64>,
    error: Option<String>,
    result_status: Option<i64>,
    result_content_type: Option<String>,
    result_bytes: Option<i64>,
    result_body: Option<Vec<u8>>,
    lease_expired: bool,
}

impl WorkJobRow {
    fn into_job(self) -> StoreResult<StoredWorkJob> {
        Ok(StoredWorkJob {
            state: JobState::parse(&self.state)?,
            id: self.id,
            kind: self.kind,
            satellite: self.satellite,
            created_at: self.created_at,
            started_at: self.started_at,
            finished_at: self.finished_at,
            progress_fraction: self.progress_fraction,
            progress_stage: self.progress_stage,
            owner: self.owner,
            error_status: self.error_status,
            error: self.error,
            result_status: self.result_status,
            result_content_type: self.result_content_type,
            result_bytes: self.result_bytes,
            result_body: self.result_body,
            lease_expired: self.lease_expired,
        })
    }
}

impl Store {
    /// Stores a job just accepted (`queued`).
    pub async fn insert_work_job(&self, job: &NewWorkJob<'_>) -> StoreResult<()> {
        let _write = self.write_permit().await?;
        sqlx::query(
            "INSERT INTO work_jobs (id, kind, satellite, state, created_at, owner, lease_until) \
             VALUES (?, ?, ?, 'queued', ?, ?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now', ?))",
        )
        .bind(job.id.to_owned())
        .bind(job.kind.to_owned())
        .bind(job.satellite.map(str::to_owned))
        .bind(job.created_at.to_owned())
        .bind(job.owner.to_owned())
        .bind(format!("{} seconds", job.lease_s))
        .execute(&self.pool)
        .await
        .map_err(|e| {
            if super::is_unique_violation(&e) {
                StoreError::Conflict {
                    entity: "work job",
                    key: job.id.to_owned(),
                }
            } else {
                e.into()
            }
        })?;
        Ok(())
    }

    /// Marks a queued job `running` from `started_at`.
    pub async fn start_work_job(&self, id: &str, started_at: &str) -> StoreResult<()> {
        let _write = self.write_permit().await?;
        let done = sqlx::query(
            "UPDATE work_jobs SET state = 'running', started_at = ? WHERE id = ? AND state = 'queued'",
        )
        .bind(started_at.to_owned())
        .bind(id.to_owned())
        .execute(&self.pool)
        .await?;
        not_found_unless(done.rows_affected(), id)
    }

    /// Extends a queued or running job's lease by `lease_s` seconds from now and writes its
    /// progress.
    pub async fn heartbeat_work_job(
        &self,
        id: &str,
        progress_fraction: f64,
        progress_stage: &str,
        lease_s: i64,
    ) -> StoreResult<()> {
        let _write = self.write_permit().await?;
        sqlx::query(            "UPDATE work_jobs SET lease_until = strftime('%Y-%m-%dT%H:%M:%SZ', 'now', ?), \
             progress_fraction = ?, progress_stage = ? WHERE id = ? AND state IN ('queued', 'running')",
        )
        .bind(format!("{lease_s} seconds"))
        .bind(progress_fraction.clamp(0.0, 1.0))
        .bind(progress_stage.to_owned())
        .bind(id.to_owned())
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Records a job's end and, in the same transaction, deletes the oldest finished jobs
    /// beyond the newest `keep`. Returns how many were deleted.
    pub async fn finish_work_job(
        &self,
        id: &str,
        end: &WorkJobEnd<'_>,
        keep: usize,
    ) -> StoreResult<u64> {
        if !end.state.is_finished() {
            return Err(StoreError::Invalid(format!(
                "work job {id}: '{}' is not an end",
                end.state.as_str()
            )));
        }
        let (_write, mut tx) = self.begin_write().await?;
        let done = sqlx::query(
            "UPDATE work_jobs SET state = ?, finished_at = ?, progress_fraction = ?, progress_stage = ?, \
             lease_until = NULL, error_status = ?, error = ?, result_status = ?, result_content_type = ?, \
             result_bytes = ?, result_body = ? WHERE id = ? AND state IN ('queued', 'running')",
        )
        .bind(end.state.as_str())
        .bind(end.finished_at.to_owned())
        .bind(end.progress_fraction.clamp(0.0, 1.0))
        .bind(end.progress_stage.to_owned())
        .bind(end.error.as_ref().map(|e| i64::from(e.status)))
        .bind(end.error.as_ref().map(|e| e.json.to_owned()))
        .bind(end.result.as_ref().map(|r| i64::from(r.status)))
        .bind(end.result.as_ref().map(|r| r.content_type.to_owned()))
        .bind(
            end.result
                .as_ref()
                .map(|r| i64::try_from(r.bytes).unwrap_or(i64::MAX)),
        )
        .bind(end.result.as_ref().and_then(|r| r.body.map(<[u8]>::to_vec)))
        .bind(id.to_owned())
        .execute(&mut *tx)
        .await?;
        not_found_unless(done.rows_affected(), id)?;
        let deleted = sqlx::query(
            "DELETE FROM work_jobs WHERE state IN ('succeeded', 'failed', 'cancelled') AND seq NOT IN \
             (SELECT seq FROM work_jobs WHERE state IN ('succeeded', 'failed', 'cancelled') ORDER BY seq DESC LIMIT ?)",
        )
        .bind(i64::try_from(keep).unwrap_or(i64::MAX))
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        Ok(deleted)
    }

    /// Deletes a job (one answered to the request that started it is not kept).
    pub async fn delete_work_job(&self, id: &str) -> StoreResult<()> {
        let _write = self.write_permit().await?;
        sqlx::query("DELETE FROM work_jobs WHERE id = ?")
            .bind(id.to_owned())
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// The job `id`, if stored.
    pub async fn get_work_job(&self, id: &str) -> StoreResult<Option<StoredWorkJob>> {
        let row: Option<WorkJobRow> = sqlx::query_as(concat!(
            "SELECT ",
            work_job_columns!(),
            " FROM work_jobs WHERE id = ?"
        ))
        .bind(id.to_owned())
        .fetch_optional(&self.pool)
        .await?;
        row.map(WorkJobRow::into_job).transpose()
    }

    /// Jobs left queued or running (by any process), oldest first, each with whether its
    /// lease has passed.
    pub async fn unfinished_work_jobs(&self) -> StoreResult<Vec<StoredWorkJob>> {
        let rows: Vec<WorkJobRow> = sqlx::query_as(concat!(
            "SELECT ",
            work_job_columns!(),
            " FROM work_jobs WHERE state IN ('queued', 'running') ORDER BY seq"
        ))
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(WorkJobRow::into_job).collect()
    }

    /// Marks a job that `owner` left queued or running `failed` with `error` (an
    /// interrupted job). `false` when it is no longer queued or running under that owner
    /// (it ended, or another process took it meanwhile).
    pub async fn fail_interrupted_work_job(
        &self,
        id: &str,
        owner: &str,
        finished_at: &str,
        error: &StoredError<'_>,
    ) -> StoreResult<bool> {
        let _write = self.write_permit().await?;
        let done = sqlx::query(            "UPDATE work_jobs SET state = 'failed', finished_at = ?, lease_until = NULL, error_status = ?, \
             error = ? WHERE id = ? AND owner = ? AND state IN ('queued', 'running')",
        )
        .bind(finished_at.to_owned())
        .bind(i64::from(error.status))
        .bind(error.json.to_owned())
        .bind(id.to_owned())
        .bind(owner.to_owned())
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// Marks a job that `owner` left queued or running `succeeded` with `result`: an
    /// interrupted job whose result was stored before its end was (a prediction's run).
    /// `false` when it is no longer queued or running under that owner.
    pub async fn succeed_interrupted_work_job(
        &self,
        id: &str,
        owner: &str,
        finished_at: &str,
        result: &StoredResult<'_>,
    ) -> StoreResult<bool> {
        let _write = self.write_permit().await?;
        let done = sqlx::query(
            "UPDATE work_jobs SET state = 'succeeded', finished_at = ?, progress_fraction = 1.0, \
             progress_stage = 'done', lease_until = NULL, result_status = ?, result_content_type = ?, \
             result_bytes = ?, result_body = ? WHERE id = ? AND owner = ? AND state IN ('queued', 'running')",
        )
        .bind(finished_at.to_owned())
        .bind(i64::from(result.status))
        .bind(result.content_type.to_owned())
        .bind(i64::try_from(result.bytes).unwrap_or(i64::MAX))
        .bind(result.body.map(<[u8]>::to_vec))
        .bind(id.to_owned())
        .bind(owner.to_owned())
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    /// How many jobs are stored (every state).
    pub async fn count_work_jobs(&self) -> StoreResult<i64> {
        Ok(sqlx::query_scalar("SELECT count(*) FROM work_jobs")
            .fetch_one(&self.pool)
            .await?)
    }
}

fn not_found_unless(rows: u64, id: &str) -> StoreResult<()> {
    if rows == 1 {
        Ok(())
    } else {
        Err(StoreError::NotFound {
            entity: "work job",
            key: id.to_owned(),
        })
    }
}
