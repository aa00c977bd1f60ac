//! `spinaxis evaluate`: honest evaluation of a model against the records (bundled, a
//! database's or a records CSV's, [`super::source`]), beside `seed001`, `persistence` and
//! `trend` on the same days. Every prediction is fitted on the records strictly before its
//! first scored day ([`crate::estimate::History`]). The computation and the JSON are
//! [`crate::evaluate::report`]'s, the same as `GET /api/v1/satellites/{name}/evaluation`.

use crate::evaluate::Evaluation;
use crate::evaluate::report::{
    EvaluationError, EvaluationReport, EvaluationRequest, run_evaluation,
};
use crate::evaluate::uncertainty::LeadUncertaintyScore;
use crate::model::ModelKind;
use crate::physics::igrf::IGRF_MAX_DEGREE;
use crate::predict::Mode;
use crate::work::Work;
use chrono::NaiveDate;
use clap::{Args, ValueEnum};
use std::io::Write;
use thiserror::Error;

/// Arguments of `spinaxis evaluate`.
#[derive(Debug, Clone, Args)]
pub struct EvaluateArgs {
    /// Satellite name (bundled: SCD1, SCD2; or the database's, or the satellite file's).
    #[arg(long)]
    pub satellite: String,
    /// Where the satellite, records and space weather come from (default: bundled).
    #[command(flatten)]
    pub data: super::source::DataArgs,
    /// The model under evaluation (compared beside seed001, persistence and trend).
    #[arg(long, value_enum, default_value = "combined")]
    pub model: ModelKind,
    /// daily-update: each day from the previous record, fitted on the records before it;
    /// no-update: from the record at --from on (a manoeuvre starts a new arc);
    /// forecast: from every record, --horizon-days ahead within its arc.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Start date (YYYY-MM-DD): the first prediction starts from this record.
    #[arg(long, value_name = "DATE", value_parser = crate::domain::parse_date)]
    pub from: NaiveDate,
    /// Last scored date (YYYY-MM-DD).
    #[arg(long, value_name = "DATE", value_parser = crate::domain::parse_date)]
    pub to: NaiveDate,
    /// Forecast mode: days ahead scored from each start record.
    #[arg(long, default_value_t = crate::evaluate::report::DEFAULT_EVALUATION_HORIZON_DAYS)]
    pub horizon_days: u32,
    /// Days of records before each prediction that the fit uses.
    #[arg(long, default_value_t = crate::evaluate::report::DEFAULT_FIT_WINDOW_DAYS)]
    pub fit_window_days: i64,
    /// Also fit a constant torque bias (3 components, satellite frame).
    #[arg(long)]
    pub fit_bias: bool,
    /// Also fit the solar-radiation torque coefficient κ (centre of pressure on the spin
    /// axis; see docs/torques-estimation.md).
    #[arg(long)]
    pub fit_srp: bool,
    /// Leave out the short-memory axial-torque correction from the recent spin-rate
    /// residuals (for comparison; see docs/torques-estimation.md).
    #[arg(long)]
    pub no_spin_rate_memory: bool,
    /// Degree of the IGRF field (1 = tilted dipole … 13).
    #[arg(long, default_value_t = IGRF_MAX_DEGREE)]
    pub field_degree: usize,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: EvalFormat,
    /// The progress bar on stderr.
    #[command(flatten)]
    pub progress: super::progress::ProgressArgs,
}

/// `--format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EvalFormat {
    /// For people.
    Table,
    /// `{"satellite", "mode", "from", "to", "models": {…}}`.
    Json,
}

/// Errors of `spinaxis evaluate`.
#[derive(Debug, Error)]
pub enum EvaluateError {
    /// The data could not be loaded.
    #[error(transparent)]
    Source(#[from] super::source::SourceError),
    /// The evaluation cannot be made (a setting, the dates, a model's failure).
    #[error("{0}")]
    Evaluation(#[from] EvaluationError),
    /// Writing the output.
    #[error("writing output: {0}")]
    Io(#[from] std::io::Error),
    /// JSON encoding.
    #[error("encoding JSON: {0}")]
    Json(#[from] serde_json::Error),
}

impl EvaluateArgs {
    /// The request these flags make.
    pub fn request(&self) -> EvaluationRequest {
        EvaluationRequest {
            horizon_days: self.horizon_days,
            fit_window_days: self.fit_window_days,
            fit_bias: self.fit_bias,
            fit_srp: self.fit_srp,
            spin_rate_memory: !self.no_spin_rate_memory,
            field_degree: self.field_degree,
            ..EvaluationRequest::new(self.model, self.mode, self.from, self.to)
        }
    }
}

/// Runs the evaluation and returns the report.
pub fn evaluation(args: &EvaluateArgs) -> Result<Evaluation, EvaluateError> {
    Ok(report(args, &Work::new())?.evaluation)
}

/// The report and, for `--model filter`, the scores of the filter's uncertainty by lead
/// (the fraction of scored days inside its 68 % and 90 % regions, the log predictive
/// density).
pub fn evaluation_with_uncertainty(
    args: &EvaluateArgs,
) -> Result<(Evaluation, Option<Vec<LeadUncertaintyScore>>), EvaluateError> {
    let r = report(args, &Work::new())?;
    Ok((r.evaluation, r.filter_uncertainty))
}

/// Loads the data and runs the evaluation under `work`.
pub fn report(args: &EvaluateArgs, work: &Work) -> Result<EvaluationReport, EvaluateError> {
    let data = args.data.load(&args.satellite, true)?;
    Ok(run_evaluation(
        &data.satellite,
        &data.records,
        &data.space_weather,
        &args.request(),
        work,
    )?)
}

/// `spinaxis evaluate`: prints the report on stdout.
pub fn run(args: &EvaluateArgs) -> Result<(), EvaluateError> {
    let label = format!("evaluating {}", args.satellite);
    let report =
        super::progress::run_with_progress(args.progress, &label, |work| report(args, work))?;
    let mut out = std::io::stdout().lock();
    match args.format {
        EvalFormat::Json => {
            serde_json::to_writer_pretty(&mut out, &report)?;
            writeln!(out)?;
        }
        EvalFormat::Table => {
            write_table(&mut out, &report.evaluation)?;
            if let Some(u) = &report.filter_uncertainty {
                write_uncertainty(&mut out, u)?;
            }
        }
    }
    Ok(())
}

/// A mean of the table to 4 decimals; `-` where nothing was scored (no mean), as the
/// JSON's `null` and `predict`'s table say it.
fn figure(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "-".to_owned()
    }
}

fn write_table(out: &mut impl Write, r: &Evaluation) -> std::io::Result<()> {
    writeln!(
        out,
        "{} {} {} .. {} (fits see only records before each scored day)",
        r.satellite, r.mode, r.from, r.to
    )?;
    writeln!(
        out,
        "{:<12} {:>9} {:>5} {:>10} {:>9} {:>9} {:>9}",
        "model", "lead_days", "n", "theta_deg", "|da|_deg", "|dd|_deg", "|dW|_rpm"
    )?;
    for (name, m) in &r.models {
        for l in &m.by_lead_day {
            writeln!(
                out,
                "{:<12} {:>9} {:>5} {:>10} {:>9} {:>9} {:>9}",
                name,
                l.lead_days,
                l.n,
                figure(l.pointing_error_deg),
                figure(l.mean_abs_d_alpha_deg),
                figure(l.mean_abs_d_delta_deg),
                figure(l.mean_abs_d_w_rpm)
            )?;
        }
        writeln!(
            out,
            "{:<12} {:>9} {:>5} {:>10} {:>9} {:>9} {:>9}",
            name,
            "all",
            m.by_lead_day.iter().map(|l| l.n).sum::<usize>(),
            figure(m.mean_pointing_error_deg),
            "",
            "",
            figure(m.mean_abs_d_w_rpm)
        )?;
    }
    if !r.left_out.is_empty() {
        writeln!(
            out,
            "left out of every model's scores (a model could not predict these days):"
        )?;
        for l in &r.left_out {
            writeln!(
                out,
                "  {} from {}: {} days from {}: {}",
                l.model, l.start, l.days, l.first_day, l.reason
            )?;
        }
    }
    for u in &r.unscored {
        writeln!(
            out,
            "{} not scored: none of its {} predictions could be made (first: {})",
            u.model, u.predictions, u.reason
        )?;
    }
    if let Some(c) = r.models.get("filter") {
        writeln!(
            out,
            "filter states (start: hyperparameters, estimates ± σ):"
        )?;
        for (start, fit) in &c.parameters {
            let est = fit["summary"].as_str().unwrap_or("no summary");
            writeln!(out, "  {start}: {est}")?;
        }
    }
    if let Some(c) = r.models.get("combined") {
        writeln!(out, "combined fits (start: estimates ± σ):")?;
        for (start, fit) in &c.parameters {
            let est = fit["summary"].as_str().unwrap_or("no summary");
            writeln!(out, "  {start}: {est}")?;
        }
    }
    Ok(())
}

fn write_uncertainty(out: &mut impl Write, u: &[LeadUncertaintyScore]) -> std::io::Result<()> {
    writeln!(
        out,
        "filter uncertainty (record = predicted state + record noise): fraction of scored days inside"
    )?;
    writeln!(
        out,
        "{:>9} {:>5} {:>8} {:>8} {:>8} {:>8} {:>10} {:>10} {:>10}",
        "lead_days", "n", "axis68", "axis90", "W68", "W90", "cone90_deg", "sigmaW_rpm", "mean_lpd"
    )?;
    for l in u {
        writeln!(
            out,
            "{:>9} {:>5} {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>10.4} {:>10.4} {:>10.3}",
            l.lead_days,
            l.n,
            l.axis_inside_68,
            l.axis_inside_90,
            l.w_inside_68,
            l.w_inside_90,
            l.mean_cone_90_deg,
            l.mean_sigma_w_rpm,
            l.mean_log_density
        )?;
    }
    Ok(())
}
