//! `spinaxis evaluate`: honest evaluation of a model against the bundled records, beside
//! `seed001`, `persistence` and `trend` on the same days. Every prediction is fitted on
//! the records strictly before its first scored day ([`crate::estimate::History`]).

use crate::estimate::filter::FilterPredictor;
use crate::estimate::{EstimateError, FitConfig, SatelliteModel};
use crate::evaluate::uncertainty::{LeadUncertaintyScore, score_uncertainty};
use crate::evaluate::{Evaluation, evaluate};
use crate::model::{ModelContext, ModelError, ModelKind, Predictor, build};
use crate::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};
use crate::predict::Mode;
use crate::work::Work;
use chrono::NaiveDate;
use clap::{Args, ValueEnum};
use std::io::Write;
use thiserror::Error;

/// Arguments of `spinaxis evaluate`.
#[derive(Debug, Clone, Args)]
pub struct EvaluateArgs {
    /// Satellite name (bundled: SCD1, SCD2).
    #[arg(long)]
    pub satellite: String,
    /// The model under evaluation (compared beside seed001, persistence and trend).
    #[arg(long, value_enum, default_value = "combined")]
    pub model: ModelKind,
    /// daily-update: each day from the previous record, fitted on the records before it;
    /// no-update: from the record at --from on (a manoeuvre starts a new arc);
    /// forecast: from every record, --horizon-days ahead within its arc.
    #[arg(long, value_enum)]
    pub mode: Mode,
    /// Start date (YYYY-MM-DD): the first prediction starts from this record.
    #[arg(long, value_name = "DATE")]
    pub from: NaiveDate,
    /// Last scored date (YYYY-MM-DD).
    #[arg(long, value_name = "DATE")]
    pub to: NaiveDate,
    /// Forecast mode: days ahead scored from each start record.
    #[arg(long, default_value_t = 7)]
    pub horizon_days: u32,
    /// Days of records before each prediction that the fit uses.
    #[arg(long, default_value_t = 14)]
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
    /// Unknown satellite or bad bundled data.
    #[error("unknown satellite {0:?} (bundled: SCD1, SCD2)")]
    UnknownSatellite(String),
    /// Bad bundled data.
    #[error("bundled data: {0}")]
    Data(String),
    /// Bad arguments.
    #[error("{0}")]
    Arguments(String),
    /// A model failed.
    #[error("{0}")]
    Model(#[from] ModelError),
    /// Writing the output.
    #[error("writing output: {0}")]
    Io(#[from] std::io::Error),
    /// JSON encoding.
    #[error("encoding JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// Runs the evaluation and returns the report.
pub fn evaluation(args: &EvaluateArgs) -> Result<Evaluation, EvaluateError> {
    Ok(evaluation_with_uncertainty(args)?.0)
}

/// The report and, for `--model filter`, the scores of the filter's uncertainty by lead
/// (the fraction of scored days inside its 68 % and 90 % regions, the log predictive
/// density).
pub fn evaluation_with_uncertainty(
    args: &EvaluateArgs,
) -> Result<(Evaluation, Option<Vec<LeadUncertaintyScore>>), EvaluateError> {
    if args.from >= args.to {
        return Err(EvaluateError::Arguments(format!(
            "--from {} must be before --to {}",
            args.from, args.to
        )));
    }
    if !(1..=crate::predict::MAX_HORIZON_DAYS).contains(&args.horizon_days) {
        return Err(EvaluateError::Arguments(format!(
            "--horizon-days {} must be in [1, {}]",
            args.horizon_days,
            crate::predict::MAX_HORIZON_DAYS
        )));
    }
    if args.fit_window_days < 1 {
        return Err(EvaluateError::Arguments(format!(
            "--fit-window-days {} must be ≥ 1",
            args.fit_window_days
        )));
    }
    let satellite = crate::bundled::satellite(&args.satellite)
        .map_err(|_| EvaluateError::UnknownSatellite(args.satellite.clone()))?;
    let records =
        crate::bundled::records(&satellite.name).map_err(|e| EvaluateError::Data(e.to_string()))?;
    let weather =
        crate::bundled::space_weather().map_err(|e| EvaluateError::Data(e.to_string()))?;
    let (first, last) = match (records.first(), records.last()) {
        (Some(f), Some(l)) => (f.date, l.date),
        _ => {
            return Err(EvaluateError::Data(format!(
                "no records for {}",
                satellite.name
            )));
        }
    };
    if args.to < first || args.from > last || !records.iter().any(|r| r.date == args.from) {
        return Err(EvaluateError::Arguments(format!(
            "--from must be a record date and the range must overlap the records ({first} to {last})"
        )));
    }
    let context = ModelContext {
        space_weather: &weather,
        orbit_records: &records,
        fit: FitConfig {
            bias: args.fit_bias,
            solar_radiation: args.fit_srp,
            window_days: args.fit_window_days,
            spin_rate_memory: !args.no_spin_rate_memory,
            ..FitConfig::default()
        },
        field_degree: args.field_degree,
        ..ModelContext::new(&satellite)
    };
    // The filter is kept as itself so that its uncertainty can be scored on the same
    // passes (they are cached inside it).
    let filter = if args.model == ModelKind::Filter {
        let igrf = IgrfModel::bundled()
            .map_err(EstimateError::from)
            .map_err(ModelError::from)?;
        Some(FilterPredictor::new(
            SatelliteModel::from_satellite(&satellite, igrf, args.field_degree)
                .map_err(ModelError::from)?,
        ))
    } else {
        None
    };
    // The model asked for, beside seed001 (`evaluate` adds persistence and trend), and
    // beside combined for the filter.
    let mut kinds = Vec::new();
    if filter.is_none() {
        kinds.push(args.model);
    } else {
        kinds.push(ModelKind::Combined);
    }
    if args.model != ModelKind::Seed001 {
        kinds.push(ModelKind::Seed001);
    }
    let models = kinds
        .into_iter()
        .map(|k| build(k, &context))
        .collect::<Result<Vec<_>, _>>()?;
    let mut predictors: Vec<&dyn Predictor> = Vec::new();
    if let Some(f) = &filter {
        predictors.push(f);
    }
    predictors.extend(models.iter().map(|m| m.as_ref()));
    let report = evaluate(
        &satellite.name,
        &predictors,
        &records,
        args.mode,
        args.horizon_days,
        args.from,
        args.to,
        &Work::new(),
    )?;
    let uncertainty = match &filter {
        Some(f) => Some(
            score_uncertainty(
                f,
                &records,
                args.mode,
                args.horizon_days,
                args.from,
                args.to,
                &Work::new(),
            )
            .map_err(ModelError::from)?,
        ),
        None => None,
    };
    Ok((report, uncertainty))
}

/// `spinaxis evaluate`: prints the report on stdout.
pub fn run(args: &EvaluateArgs) -> Result<(), EvaluateError> {
    let (report, uncertainty) = evaluation_with_uncertainty(args)?;
    let mut out = std::io::stdout().lock();
    match args.format {
        EvalFormat::Json => {
            let mut v = serde_json::to_value(&report)?;
            if let (Some(u), Some(o)) = (&uncertainty, v.as_object_mut()) {
                o.insert("filter_uncertainty".into(), serde_json::to_value(u)?);
            }
            serde_json::to_writer_pretty(&mut out, &v)?;
            writeln!(out)?;
        }
        EvalFormat::Table => {
            write_table(&mut out, &report)?;
            if let Some(u) = &uncertainty {
                write_uncertainty(&mut out, u)?;
            }
        }
    }
    Ok(())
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
                "{:<12} {:>9} {:>5} {:>10.4} {:>9.4} {:>9.4} {:>9.4}",
                name,
                l.lead_days,
                l.n,
                l.pointing_error_deg,
                l.d_alpha_deg,
                l.d_delta_deg,
                l.d_w_rpm
            )?;
        }
        writeln!(
            out,
            "{:<12} {:>9} {:>5} {:>10.4} {:>9} {:>9} {:>9.4}",
            name,
            "all",
            m.by_lead_day.iter().map(|l| l.n).sum::<usize>(),
            m.mean_pointing_error_deg,
            "",
            "",
            m.mean_abs_d_w_rpm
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
