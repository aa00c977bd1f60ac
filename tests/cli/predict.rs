//! `spinaxis predict` end to end: the real binary on the bundled data (no database).

use crate::support::bin::{spinaxis, stdout};

const FIELDS: &str = "date,alpha_deg,delta_deg,w_rpm,sun_aspect_deg,rec_alpha_deg,rec_delta_deg,rec_w_rpm,\
rec_sun_aspect_deg,rec_axis_sun_aspect_deg,d_alpha_deg,d_delta_deg,d_w_rpm,d_sun_aspect_deg,pointing_error_deg,\
manoeuvre,sun_aspect_out_of_band,pointing_error_exceeded,spin_rate_error_exceeded,record_sun_aspect_inconsistent,\
axis_cone_90_deg,w_sigma_rpm,sun_aspect_sigma_deg,sun_aspect_out_of_band_probability,\
axis_cov_east_rad2,axis_cov_east_north_rad2,axis_cov_north_rad2";

/// The five flag columns, then the uncertainty columns (empty for models that give none).
const FLAG_COLUMNS: std::ops::Range<usize> = 15..20;

#[test]
fn csv_has_one_header_row_then_rows_with_boolean_flags() {
    for (sat, mode, manoeuvres) in [
        ("SCD1", "daily-update", 0),
        ("SCD2", "daily-update", 5),
        ("SCD1", "no-update", 0),
        ("SCD2", "no-update", 5),
    ] {
        let o = spinaxis(&[
            "predict",
            "--satellite",
            sat,
            "--mode",
            mode,
            "--format",
            "csv",
        ]);
        assert!(
            o.status.success(),
            "{sat} {mode}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let text = stdout(&o);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], FIELDS);
        assert_eq!(
            lines.len(),
            1 + 39 + 7,
            "{sat} {mode}: header, 39 record rows, 7 forecast rows"
        );
        let ncol = FIELDS.split(',').count();
        for line in &lines[1..] {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), ncol, "{line}");
            for flag in &cells[FLAG_COLUMNS] {
                assert!(*flag == "true" || *flag == "false", "{line}");
            }
            // The default model (seed001) gives no uncertainty.
            assert!(
                cells[FLAG_COLUMNS.end..].iter().all(|c| c.is_empty()),
                "{line}"
            );
            assert!(cells[1].parse::<f64>().is_ok() && cells[4].parse::<f64>().is_ok());
        }
        let flagged = lines[1..]
            .iter()
            .filter(|l| l.split(',').nth(15) == Some("true"))
            .count();
        assert_eq!(flagged, manoeuvres, "{sat} {mode} manoeuvre rows");
        // Forecast rows: recorded fields empty.
        let last: Vec<&str> = lines.last().unwrap().split(',').collect();
        assert!(last[5..15].iter().all(|c| c.is_empty()), "{last:?}");
    }
}

#[test]
fn json_has_satellite_mode_model_rows_summary() {
    let o = spinaxis(&[
        "predict",
        "--satellite",
        "scd2",
        "--mode",
        "no-update",
        "--model",
        "seed001-as-published",
        "--from",
        "2002-02-01",
        "--to",
        "2002-02-03",
        "--horizon-days",
        "2",
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["satellite"], "SCD2");
    assert_eq!(v["mode"], "no-update");
    assert_eq!(v["model"], "seed001-as-published");
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 + 2);
    assert_eq!(rows[0]["date"], "2002-02-02");
    assert_eq!(rows[3]["date"], "2002-02-05");
    assert!(rows[3]["rec_alpha_deg"].is_null());
    assert_eq!(v["summary"]["pointing_error_deg"]["count"], 2);
    assert!(v["summary"]["pointing_error_deg"]["std"].as_f64().unwrap() > 0.0);
}

#[test]
fn table_is_for_people() {
    let o = spinaxis(&[
        "predict",
        "--satellite",
        "SCD2",
        "--mode",
        "daily-update",
        "--horizon-days",
        "0",
    ]);
    assert!(o.status.success());
    let text = stdout(&o);
    assert!(text.starts_with("SCD2 — mode daily-update, model seed001"));
    assert!(
        text.contains("2002-02-05") && text.contains("| M"),
        "manoeuvre rows are marked"
    );
    assert!(text.contains("5 manoeuvre rows left out"));
    assert!(text.contains("θ        n =  34"));
    assert!(
        !text.contains("cone90°"),
        "a model without uncertainty has no uncertainty columns"
    );
}

#[test]
fn table_of_a_model_with_uncertainty_shows_it_on_every_row() {
    let o = spinaxis(&[
        "predict",
        "--satellite",
        "SCD2",
        "--mode",
        "daily-update",
        "--model",
        "filter",
        "--from",
        "2002-02-20",
        "--to",
        "2002-02-28",
        "--horizon-days",
        "3",
    ]);
    assert!(o.status.success());
    let text = stdout(&o);
    let header = text
        .lines()
        .find(|l| l.starts_with("date "))
        .expect("a header line");
    let columns: Vec<&str> = header.split('|').map(str::trim).collect();
    assert_eq!(columns[1], "cone90°     σW  σθ'° P(out)", "{header}");
    let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("2002-")).collect();
    assert_eq!(
        rows.len(),
        8 + 3,
        "8 record days after the first, 3 forecast days"
    );
    for row in rows {
        let cells: Vec<f64> = row
            .split('|')
            .nth(1)
            .unwrap()
            .split_whitespace()
            .map(|c| {
                c.parse()
                    .unwrap_or_else(|_| panic!("not a number in {row}"))
            })
            .collect();
        let [cone_deg, w_sigma_rpm, sun_aspect_sigma_deg, p_out] = cells[..] else {
            panic!("four uncertainty cells in {row}");
        };
        assert!(
            cone_deg > 0.0 && w_sigma_rpm > 0.0 && sun_aspect_sigma_deg > 0.0,
            "{row}"
        );
        assert!((0.0..=1.0).contains(&p_out), "{row}");
    }
    assert!(text.contains("uncertainty: cone90° half-angle"));
}

fn assert_one_line_error(args: &[&str], needle: &str) {
    let o = spinaxis(args);
    assert!(!o.status.success(), "{args:?} must fail");
    assert!(o.stdout.is_empty(), "{args:?}: nothing on stdout");
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: one line, got {err:?}"
    );
    assert!(err.contains(needle), "{args:?}: {err:?}");
}

#[test]
fn bad_input_gives_a_one_line_error_and_non_zero_exit() {
    assert_one_line_error(
        &["predict", "--satellite", "SCD3", "--mode", "daily-update"],
        "unknown satellite \"SCD3\"",
    );
    assert_one_line_error(
        &[
            "predict",
            "--satellite",
            "SCD1",
            "--mode",
            "daily-update",
            "--from",
            "1993-13-01",
        ],
        "--from",
    );
    assert_one_line_error(
        &[
            "predict",
            "--satellite",
            "SCD1",
            "--mode",
            "daily-update",
            "--to",
            "24/07/1993",
        ],
        "--to",
    );
    assert_one_line_error(
        &[
            "predict",
            "--satellite",
            "SCD1",
            "--mode",
            "daily-update",
            "--from",
            "1990-01-01",
            "--to",
            "1990-02-01",
        ],
        "no records for SCD1",
    );
    assert_one_line_error(
        &[
            "predict",
            "--satellite",
            "SCD1",
            "--mode",
            "daily-update",
            "--from",
            "1993-08-02",
            "--to",
            "1993-08-01",
        ],
        "invalid date range",
    );
    assert_one_line_error(
        &["predict", "--satellite", "SCD1", "--mode", "weekly"],
        "--mode",
    );
    assert_one_line_error(&["predict", "--mode", "no-update"], "--satellite");
    // a value the engine refuses is named by its flag
    assert_one_line_error(
        &[
            "predict",
            "--satellite",
            "SCD1",
            "--mode",
            "daily-update",
            "--horizon-days",
            "100000",
        ],
        "error: --horizon-days: ",
    );
}

#[test]
fn help_goes_to_stdout_with_success() {
    let o = spinaxis(&["predict", "--help"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("--horizon-days"));
}

/// The values a subcommand's `--help` lists for `flag` ("Possible values:" entries of its
/// section).
fn listed_values(subcommand: &str, flag: &str) -> Vec<String> {
    let o = spinaxis(&[subcommand, "--help"]);
    assert!(o.status.success());
    let text = stdout(&o);
    let opens = |l: &str| l.trim_start().starts_with('-') && !l.trim_start().starts_with("- ");
    let section: Vec<&str> = text
        .lines()
        .skip_while(|l| !(opens(l) && l.contains(&format!("--{flag} "))))
        .enumerate()
        .take_while(|(i, l)| *i == 0 || !opens(l))
        .map(|(_, l)| l)
        .collect();
    assert!(!section.is_empty(), "no --{flag} in {text}");
    section
        .iter()
        .filter_map(|l| l.trim_start().strip_prefix("- "))
        .filter_map(|l| l.split_once(':').map(|(v, _)| v.trim().to_owned()))
        .collect()
}

/// `predict` runs the engine's modes only: its help lists daily-update and no-update, not
/// the evaluation mode `forecast`, and refuses `forecast` as it refuses any unknown value;
/// `evaluate` still lists all three.
#[test]
fn predict_lists_only_the_modes_it_runs() {
    assert_eq!(
        listed_values("predict", "mode"),
        ["daily-update", "no-update"]
    );
    assert_eq!(
        listed_values("evaluate", "mode"),
        ["daily-update", "no-update", "forecast"]
    );
    let o = spinaxis(&["predict", "--satellite", "SCD1", "--mode", "forecast"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("invalid value 'forecast'") && err.contains("daily-update, no-update"),
        "{err}"
    );
}

/// A flag's value out of its range, or a range whose start is after its end, is a bad
/// argument (status 2, as clap's own refusals); a satellite without records in the range
/// is a failure (1).
#[test]
fn a_bad_argument_exits_2_and_a_failure_1() {
    let base = ["predict", "--satellite", "SCD1", "--mode", "daily-update"];
    for (extra, status) in [
        (&["--horizon-days", "100000"][..], 2),
        (&["--from", "1993-08-02", "--to", "1993-08-01"][..], 2),
        (&["--mode", "weekly"][..], 2),
        (&["--from", "1990-01-01", "--to", "1990-02-01"][..], 1),
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let o = spinaxis(&args);
        assert_eq!(
            o.status.code(),
            Some(status),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// A records file is read as the import reads it: its rows in any order (a correction
/// appended at the end), and a record dated after tomorrow refused naming its row.
#[test]
fn a_records_file_is_taken_in_date_order_and_a_record_after_tomorrow_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scd2_records.csv"),
    )
    .unwrap();
    let mut rows: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .collect();
    let header = rows.remove(0);
    let in_order = dir.path().join("in_order.csv");
    std::fs::write(&in_order, [vec![header], rows.clone()].concat().join("\n")).unwrap();
    let mut shuffled_rows = rows.clone();
    shuffled_rows.swap(3, 30);
    shuffled_rows.reverse();
    let shuffled = dir.path().join("shuffled.csv");
    std::fs::write(&shuffled, [vec![header], shuffled_rows].concat().join("\n")).unwrap();
    let run = |file: &std::path::Path| {
        let o = spinaxis(&[
            "predict",
            "--records",
            file.to_str().unwrap(),
            "--satellite",
            "SCD2",
            "--mode",
            "daily-update",
            "--model",
            "persistence",
            "--format",
            "csv",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        o.stdout
    };
    assert_eq!(run(&shuffled), run(&in_order));
    let mut future = rows.clone();
    let last = future.len();
    let typo = future[last - 1].replacen("2002-", "2092-", 1);
    future.push(&typo);
    let with_future = dir.path().join("future.csv");
    std::fs::write(&with_future, [vec![header], future].concat().join("\n")).unwrap();
    let o = spinaxis(&[
        "predict",
        "--records",
        with_future.to_str().unwrap(),
        "--satellite",
        "SCD2",
        "--mode",
        "daily-update",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("row {}, field date: 2092-", last + 1)) && err.contains("tomorrow"),
        "{err}"
    );
}
