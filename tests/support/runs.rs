//! Prediction runs for the store's tests of lists and outputs.

use spinaxis::predict::Mode;
use spinaxis::store::NewRun;

/// A `persistence` run of SCD1 in `mode` without rows or metadata (what a list shows is
/// its header).
pub fn header_only_run(mode: Mode) -> NewRun {
    NewRun {
        satellite: "SCD1".into(),
        satellite_row: None,
        mode,
        model: "persistence".into(),
        parameters: serde_json::json!({}),
        from_date: None,
        to_date: None,
        horizon_days: 0,
        summary: serde_json::json!({}),
        metadata: serde_json::json!({}),
        rows: Vec::new(),
        work_job_id: None,
    }
}
