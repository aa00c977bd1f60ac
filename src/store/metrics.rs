//! What `/metrics` reads from the database at each scrape: the jobs by kind and outcome
//! with their summed durations, the latest nightly job, each active satellite's latest
//! record, and the store's size. Read from
//! the tables rather than counted in memory, so jobs run by `spinaxis nightly` in another
//! process count too.

use super::{Store, StoreResult};

/// Jobs of one kind and status.
#[derive(Debug, Clone, PartialEq)]
pub struct JobOutcomeCount {
    /// Job kind (`nightly`).
    pub kind: String,
    /// Status (`queued`, `running`, `succeeded`, `failed`, …).
    pub status: String,
    /// How many jobs.
    pub count: i64,
    /// Summed run time of the finished ones (s).
    pub duration_sum_s: f64,
}

/// The most recent nightly job.
#[derive(Debug, Clone, PartialEq)]
pub struct LatestJob {
    /// Its status.
    pub status: String,
    /// Seconds since it finished (or, unfinished, since it started or was queued).
    pub age_s: f64,
    /// Each satellite's part of it, from its summary: (satellite, `succeeded`, `stale`,
    /// `failed`, `deleted`, or `not_run` for an active satellite a night of other
    /// satellites left for a later job); empty while it has no summary. A job `succeeded`
    /// when at least one satellite did, so a satellite failing every night shows only
    /// here.
    pub satellites: Vec<(String, String)>,
    /// The satellites active now: what a job that failed as a whole (killed, not re-run
    /// after its attempts, no satellites in its summary) failed to forecast.
    pub active_satellites: usize,
}

impl LatestJob {
    /// How many of its satellites failed or were not run (the active satellites it gave no
    /// forecast for). A `failed` job without per-satellite outcomes
    /// (it failed as a whole: interrupted past its attempts, or the satellites could not
    /// be listed) forecast none of them: every active satellite counts as failed, so
    /// that an alert on failed satellites fires for it too.
    pub fn failed_satellites(&self) -> usize {
        if self.status == "failed" && self.satellites.is_empty() {
            return self.active_satellites;
        }
        self.satellites
            .iter()
            .filter(|(_, status)| status == "failed" || status == NOT_RUN)
            .count()
    }
}

/// The status of an active satellite a nightly job did not run (its summary's `not_run`).
pub const NOT_RUN: &str = "not_run";

/// The (satellite, status) pairs of a nightly job's summary (`satellites[].satellite`,
/// `.status`, then each of `not_run` as [`NOT_RUN`]); none when the summary is absent or
/// not of that shape.
fn satellite_outcomes(summary: Option<&str>) -> Vec<(String, String)> {
    let Some(value) = summary.and_then(|s| serde_json::from_str::<serde_json::Value>(s).ok())
    else {
        return Vec::new();
    };
    let ran = value["satellites"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|o| {
            Some((
                o["satellite"].as_str()?.to_owned(),
                o["status"].as_str()?.to_owned(),
            ))
        });
    let not_run = value["not_run"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|n| Some((n.as_str()?.to_owned(), NOT_RUN.to_owned())));
    ran.chain(not_run).collect()
}

/// The database-side values of `/metrics`.
#[derive(Debug, Clone, PartialEq)]
pub struct StoreMetrics {
    /// Jobs by kind and status.
    pub jobs: Vec<JobOutcomeCount>,
    /// The most recent nightly job; `None` when no nightly job is stored (its age is then
    /// left out of `/metrics`, not 0: a rule must alert on its absence).
    pub latest_nightly: Option<LatestJob>,
    /// Each active satellite with records: its name and the time from 00:00 UTC of its
    /// latest record's date up to today to now (s; a record dated later does not count). A satellite without records has none (a rule
    /// alerts on the absence as on a large age).
    pub latest_record_ages: Vec<(String, f64)>,
    /// Size of the database (page count × page size, bytes; the `-wal` not included).
    pub size_bytes: i64,
}

impl Store {
    /// Reads the values of [`StoreMetrics`].
    pub async fn metrics(&self) -> StoreResult<StoreMetrics> {
        let rows: Vec<(String, String, i64, Option<f64>)> = sqlx::query_as(
            "SELECT kind, status, COUNT(*), \
             SUM((julianday(finished_at) - julianday(started_at)) * 86400.0) \
             FROM jobs GROUP BY kind, status ORDER BY kind, status",
        )
        .fetch_all(&self.pool)
        .await?;
        let jobs = rows
            .into_iter()
            .map(|(kind, status, count, d)| JobOutcomeCount {
                kind,
                status,
                count,
                duration_sum_s: d.unwrap_or(0.0).max(0.0),
            })
            .collect();
        let latest: Option<(String, Option<f64>, Option<String>)> = sqlx::query_as(
            "SELECT status, (julianday('now') - julianday(replace(replace(COALESCE(finished_at, started_at, created_at), 'T', ' '), 'Z', ''))) * 86400.0, summary \
             FROM jobs WHERE kind = 'nightly' ORDER BY for_date DESC, id DESC LIMIT 1",
        )
        .fetch_optional(&self.pool)
        .await?;
        // MAX(date) per satellite from the (satellite_id, date) unique index; a record
        // dated after today is not the latest determination (the nightly job does not use
        // it before its date either)
        let latest_record_ages: Vec<(String, f64)> = sqlx::query_as(
            "SELECT s.name, (julianday('now') - julianday(MAX(r.date))) * 86400.0 \
             FROM satellites s JOIN records r ON r.satellite_id = s.id \
             WHERE s.active = 1 AND r.date <= date('now') GROUP BY s.id ORDER BY s.name",
        )
        .fetch_all(&self.pool)
        .await?;
        let active_satellites: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM satellites WHERE active = 1")
                .fetch_one(&self.pool)
                .await?;
        let page_count: i64 = sqlx::query_scalar("PRAGMA page_count")
            .fetch_one(&self.pool)
            .await?;
        let page_size: i64 = sqlx::query_scalar("PRAGMA page_size")
            .fetch_one(&self.pool)
            .await?;
        Ok(StoreMetrics {
            jobs,
            latest_nightly: latest.map(|(status, age, summary)| LatestJob {
                status,
                age_s: age.unwrap_or(0.0).max(0.0),
                satellites: satellite_outcomes(summary.as_deref()),
                active_satellites: usize::try_from(active_satellites).unwrap_or(0),
            }),
            latest_record_ages,
            size_bytes: page_count * page_size,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_satellites_a_night_did_not_run_are_read_from_its_summary() {
        let summary = r#"{"satellites": [{"satellite": "SCD1", "status": "succeeded"}], "not_run": ["SCD2"]}"#;
        assert_eq!(
            satellite_outcomes(Some(summary)),
            [
                ("SCD1".to_owned(), "succeeded".to_owned()),
                ("SCD2".to_owned(), NOT_RUN.to_owned())
            ]
        );
        assert!(satellite_outcomes(Some("{}")).is_empty());
        assert!(satellite_outcomes(None).is_empty());
    }

    fn job(status: &str, satellites: &[(&str, &str)]) -> LatestJob {
        LatestJob {
            status: status.into(),
            age_s: 0.0,
            satellites: satellites
                .iter()
                .map(|(s, o)| ((*s).to_owned(), (*o).to_owned()))
                .collect(),
            active_satellites: 2,
        }
    }

    #[test]
    fn a_job_failed_as_a_whole_counts_every_active_satellite_as_failed() {
        // killed past its attempts: no satellite outcome, none forecast
        assert_eq!(job("failed", &[]).failed_satellites(), 2);
        // with outcomes, the failed ones only
        let one = job("failed", &[("SCD1", "failed"), ("SCD2", "stale")]);
        assert_eq!(one.failed_satellites(), 1);
        let ok = job("succeeded", &[("SCD1", "succeeded"), ("SCD2", "failed")]);
        assert_eq!(ok.failed_satellites(), 1);
        // a night of SCD1 alone gave SCD2 no forecast
        let alone = job("failed", &[("SCD1", "succeeded"), ("SCD2", NOT_RUN)]);
        assert_eq!(alone.failed_satellites(), 1);
        // still running: nothing has failed yet
        assert_eq!(job("running", &[]).failed_satellites(), 0);
    }
}
