//! `spinaxis predict`: the daily engine over the bundled records, a database's or a
//! records CSV's ([`super::source`]), printed as a table, CSV or JSON.

use crate::model::ModelKind;
use crate::predict::{Mode, PredictError, PredictOptions, PredictionRow, PredictionRun, Stats};
use chrono::NaiveDate;
use clap::{Args, ValueEnum};
use std::io::Write;
use thiserror::Error;

/// Arguments of `spinaxis predict`.
#[derive(Debug, Clone, Args)]
pub struct PredictArgs {
    /// Satellite name (bundled: SCD1, SCD2; or the database's, or the satellite file's).
    #[arg(long)]
    pub satellite: String,
    /// Where the satellite, records and space weather come from (default: bundled).
    #[command(flatten)]
    pub data: super::source::DataArgs,
    /// daily-update: each day starts from the previous record; no-update: arcs propagate
    /// from their first record (a manoeuvre record starts a new arc).
    #[arg(long, value_parser = super::run_mode_parser())]
    pub mode: Mode,
    /// Model.
    #[arg(long, value_enum, default_value = "seed001")]
    pub model: ModelKind,
    /// First record date used (YYYY-MM-DD); default: the first record.
    #[arg(long, value_name = "DATE", value_parser = crate::domain::parse_date)]
    pub from: Option<NaiveDate>,
    /// Last record date used (YYYY-MM-DD); default: the last record.
    #[arg(long, value_name = "DATE", value_parser = crate::domain::parse_date)]
    pub to: Option<NaiveDate>,
    /// Forecast days after the last record used.
    #[arg(long, default_value_t = crate::predict::DEFAULT_HORIZON_DAYS)]
    pub horizon_days: u32,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: Format,
    /// The progress bar on stderr.
    #[command(flatten)]
    pub progress: super::progress::ProgressArgs,
}

/// `--format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Aligned columns and a summary, for people.
    Table,
    /// One header row with the field names, then one line per row.
    Csv,
    /// `{"satellite", "mode", "model", "rows", "summary", "metadata"}`.
    Json,
}

/// Errors of `spinaxis predict`.
#[derive(Debug, Error)]
pub enum PredictCliError {
    /// The data could not be loaded.
    #[error(transparent)]
    Source(#[from] super::source::SourceError),
    /// The engine refused or failed.
    #[error(transparent)]
    Predict(#[from] PredictError),
    /// A flag's value the engine refused.
    #[error("--{flag}: {reason}")]
    Flag {
        /// The flag, without its dashes.
        flag: String,
        /// What is wrong, with the value.
        reason: String,
    },
    /// Writing the output failed.
    #[error("writing output: {0}")]
    Io(#[from] std::io::Error),
    /// Writing CSV failed.
    #[error("writing CSV: {0}")]
    Csv(#[from] csv::Error),
    /// Writing JSON failed.
    #[error("writing JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// Runs `spinaxis predict` and prints to stdout.
pub fn run(args: &PredictArgs) -> Result<(), PredictCliError> {
    let options = PredictOptions {
        mode: args.mode,
        model: args.model,
        from: args.from,
        to: args.to,
        horizon_days: args.horizon_days,
        space_weather_override: None,
    };
    let data = args.data.load(&args.satellite, true)?;
    let label = format!("predicting {}", args.satellite);
    let mut run = super::progress::run_with_progress(args.progress, &label, |work| {
        crate::predict::predict(
            &data.satellite,
            &data.records,
            &data.space_weather,
            &options,
            work,
        )
    })
    .map_err(flag_error)?;
    run.metadata.record_element_sets(&data.element_sets);
    // A closed pipe (`spinaxis predict … | head`) is no error of ours: the command line's
    // top level ends such a command with success (`cli::is_broken_pipe`).
    write_output(args.format, &run)
}

/// The engine's refusal of an option, named as the command line's flag (`--horizon-days`
/// for the engine's `horizon_days`), for the options that have one.
fn flag_error(e: PredictError) -> PredictCliError {
    match e {
        PredictError::InvalidOption { name, reason }
            if matches!(name, "model" | "mode" | "horizon_days") =>
        {
            PredictCliError::Flag {
                flag: name.replace('_', "-"),
                reason,
            }
        }
        other => other.into(),
    }
}

fn write_output(format: Format, run: &PredictionRun) -> Result<(), PredictCliError> {
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    match format {
        Format::Table => write_table(&mut out, run)?,
        Format::Csv => write_csv(&mut out, &run.rows)?,
        Format::Json => {
            serde_json::to_writer_pretty(&mut out, run)?;
            writeln!(out)?;
        }
    }
    out.flush()?;
    Ok(())
}

/// CSV: one header row with the [`PredictionRow`] field names, flags as `true`/`false`,
/// empty cells for absent values.
pub fn write_csv<W: Write>(out: W, rows: &[PredictionRow]) -> Result<(), PredictCliError> {
    let mut w = csv::Writer::from_writer(out);
    for row in rows {
        w.serialize(row)?;
    }
    w.flush()?;
    Ok(())
}

fn opt(v: Option<f64>, width: usize, decimals: usize) -> String {
    v.map_or_else(
        || format!("{:>width$}", "-"),
        |x| format!("{x:>width$.decimals$}"),
    )
}

fn stats_line(name: &str, unit: &str, s: &Stats) -> String {
    let mean = s
        .mean
        .map_or_else(|| "-".to_string(), |m| format!("{m:+.4}"));
    let std = s.std.map_or_else(|| "-".to_string(), |m| format!("{m:.4}"));
    format!(
        "  {name:<8} n = {:>3}  mean = {mean:>9} {unit}  std = {std:>7} {unit}",
        s.count
    )
}

/// The table for people: one line per day, then the summary.
pub fn write_table<W: Write>(mut out: W, run: &PredictionRun) -> Result<(), PredictCliError> {
    writeln!(
        out,
        "{} — mode {}, model {}",
        run.satellite, run.mode, run.model
    )?;
    for note in &run.metadata.notes {
        writeln!(out, "  note: {note}")?;
    }
    // The model's uncertainty (90 % cone of the axis, σ of W and θ', P(θ' out of band)),
    // in columns of its own when the run carries it.
    let uncertain = run.rows.iter().any(|r| r.axis_cone_90_deg.is_some());
    let uncertainty_header = if uncertain {
        format!(
            " {:>7} {:>6} {:>5} {:>6} |",
            "cone90°", "σW", "σθ'°", "P(out)"
        )
    } else {
        String::new()
    };
    writeln!(
        out,
        "{:<10} {:>8} {:>7} {:>7} {:>6} |{uncertainty_header} {:>8} {:>7} {:>7} {:>6} | {:>7} {:>7} {:>6} {:>6} | flags",
        "date",
        "alpha°",
        "delta°",
        "W rpm",
        "θ'°",
        "rec α°",
        "rec δ°",
        "rec rpm",
        "rec θ'",
        "Δα°",
        "Δδ°",
        "ΔW rpm",
        "θ°"
    )?;
    for r in &run.rows {
        let mut flags = String::new();
        for (set, c) in [
            (r.manoeuvre, 'M'),
            (r.sun_aspect_out_of_band, 'B'),
            (r.pointing_error_exceeded, 'P'),
            (r.spin_rate_error_exceeded, 'W'),
            (r.record_sun_aspect_inconsistent, 'S'),
        ] {
            if set {
                flags.push(c);
            }
        }
        if r.is_forecast() {
            flags.push_str("forecast");
        }
        let uncertainty = if uncertain {
            format!(
                " {} {} {} {} |",
                opt(r.axis_cone_90_deg, 7, 3),
                opt(r.w_sigma_rpm, 6, 3),
                opt(r.sun_aspect_sigma_deg, 5, 2),
                opt(r.sun_aspect_out_of_band_probability, 6, 3)
            )
        } else {
            String::new()
        };
        writeln!(
            out,
            "{:<10} {:>8.3} {:>7.3} {:>7.3} {:>6.2} |{uncertainty} {} {} {} {} | {} {} {} {} | {}",
            r.date,
            r.alpha_deg,
            r.delta_deg,
            r.w_rpm,
            r.sun_aspect_deg,
            opt(r.rec_alpha_deg, 8, 3),
            opt(r.rec_delta_deg, 7, 3),
            opt(r.rec_w_rpm, 7, 3),
            opt(r.rec_sun_aspect_deg, 6, 2),
            opt(r.d_alpha_deg, 7, 3),
            opt(r.d_delta_deg, 7, 3),
            opt(r.d_w_rpm, 6, 3),
            opt(r.pointing_error_deg, 6, 3),
            flags
        )?;
    }
    let s = &run.summary;
    writeln!(
        out,
        "flags: M manoeuvre (left out of the statistics), B θ' out of band, P θ > tolerance, W |ΔW| > tolerance, S recorded θ' inconsistent"
    )?;
    if uncertain {
        writeln!(
            out,
            "uncertainty: cone90° half-angle of the cone about the predicted axis holding 90 % of its error, σW (rpm) and σθ'° one σ, P(out) probability that θ' is outside the band"
        )?;
    }
    writeln!(
        out,
        "summary: {} record rows ({} manoeuvre rows left out), {} forecast rows",
        s.record_rows, s.manoeuvre_rows_excluded, s.forecast_rows
    )?;
    writeln!(out, "{}", stats_line("Δα", "deg", &s.d_alpha_deg))?;
    writeln!(out, "{}", stats_line("Δδ", "deg", &s.d_delta_deg))?;
    writeln!(out, "{}", stats_line("ΔW", "rpm", &s.d_w_rpm))?;
    writeln!(out, "{}", stats_line("Δθ'", "deg", &s.d_sun_aspect_deg))?;
    writeln!(out, "{}", stats_line("θ", "deg", &s.pointing_error_deg))?;
    let f = &s.flags;
    for (name, fs) in [
        ("θ' out of band", f.sun_aspect_out_of_band),
        ("pointing error exceeded", f.pointing_error_exceeded),
        ("spin-rate error exceeded", f.spin_rate_error_exceeded),
        ("recorded θ' inconsistent", f.record_sun_aspect_inconsistent),
    ] {
        let first = fs
            .first_date
            .map_or_else(|| "-".to_string(), |d: NaiveDate| d.to_string());
        writeln!(out, "  {name:<26} {:>3} days, first {first}", fs.count)?;
    }
    Ok(())
}
