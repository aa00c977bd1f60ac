//! `spinaxis simulate`: the numerical attitude propagator of seed 000 (quaternions + Euler
//! equations, eddy-current torque in a tilted dipole field) from the command line.
//!
//! ```text
//! spinaxis simulate --satellite SCD1 --duration-s 3000 --output-step-s 300 --torque both \
//!     [--rtol 1e-12] [--format table|csv|json] [overrides…]
//! ```
//!
//! Defaults: the satellite's inertias, eddy coefficient and reference orbit/epoch (seed 000
//! Table 01, the bundled `data/satellites.json`) and the initial attitude of Table 01
//! (`--initial table01`) or the one seed 000's Tables 02–07 really started from
//! (`--initial seed-tables`, ERRATA 7). Every value can be overridden. The arguments map
//! onto a [`SimulationSpec`]; [`crate::simulation`] builds and runs it.
//!
//! CSV columns: `t_s`, then for each run made (`free_`, `eddy_`, `diff_` = eddy − free)
//! `q1,q2,q3,q4,p_rad_s,q_rad_s,r_rad_s,w_rad_s,alpha_deg,delta_deg`.

use super::UsageError;
use crate::physics::rigid_body::SimulationConfig;
use crate::simulation::{
    DipoleStrength, EdgeColumns, InitialPreset, RUN_COLUMNS, SimulationError, SimulationInputs,
    SimulationOutput, SimulationSpec, TorqueSelection, parse_epoch,
};
use anyhow::Context;
use std::io::Write;

/// Which runs to make.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TorqueArg {
    /// Torque-free and eddy-current runs and their difference.
    Both,
    /// Eddy-current run only.
    Eddy,
    /// Torque-free run only.
    None,
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// Aligned text columns for reading.
    Table,
    /// CSV with the columns of the module documentation.
    Csv,
    /// One JSON document.
    Json,
}

/// Initial-attitude preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InitialArg {
    /// α, δ and r₀ as printed in seed 000 Table 01.
    Table01,
    /// The α, δ and spin rate seed 000's Tables 02–07 really started from (ERRATA 7).
    SeedTables,
}

/// Which dipole strength to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DipoleStrengthArg {
    /// K = R³|g| from the IGRF coefficients of the epoch.
    Igrf,
    /// Wertz's R³H₀ = 7.943e15 Wb·m, the value seed 000 used (ERRATA 3).
    Wertz,
}

/// Arguments of `spinaxis simulate`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct SimulateArgs {
    /// Satellite name (bundled: SCD1, SCD2; or the database's, or the satellite file's).
    #[arg(long, default_value = "SCD1")]
    pub satellite: String,
    /// Where the satellite's parameters come from (default: bundled; the simulation
    /// takes no records).
    #[command(flatten)]
    pub data: super::source::DataArgs,
    /// Length of the simulation (s).
    #[arg(long, default_value_t = 3000.0, allow_hyphen_values = true)]
    pub duration_s: f64,
    /// Output interval (s); the last row is at the duration.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    pub output_step_s: f64,
    /// Runs: both (free, eddy and their difference), eddy, or none (torque-free only).
    #[arg(long, value_enum, default_value_t = TorqueArg::Both)]
    pub torque: TorqueArg,
    /// Relative tolerance of the DOP853 integrator.
    #[arg(long, default_value_t = 1e-12)]
    pub rtol: f64,
    /// Absolute tolerance of the DOP853 integrator.
    #[arg(long, default_value_t = 1e-14)]
    pub atol: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    pub format: FormatArg,
    /// Initial-attitude preset (overridden by --alpha-deg, --delta-deg, --spin-rate-rpm).
    #[arg(long, value_enum, default_value_t = InitialArg::Table01)]
    pub initial: InitialArg,
    /// Eddy-current coefficient P (m⁴/Ω), |P| at most 1e5 (the bound of a satellite's
    /// own); default from the satellite parameters.
    #[arg(long, allow_hyphen_values = true)]
    pub eddy_coefficient: Option<f64>,
    /// Accept a negative eddy-current coefficient (it spins the satellite up; ERRATA 6).
    #[arg(long)]
    pub allow_negative_eddy: bool,
    /// Initial spin rate r₀ (rpm) about the body z axis.
    #[arg(long, allow_hyphen_values = true)]
    pub spin_rate_rpm: Option<f64>,
    /// Initial spin-axis right ascension α (deg).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha_deg: Option<f64>,
    /// Initial spin-axis declination δ (deg).
    #[arg(long, allow_hyphen_values = true)]
    pub delta_deg: Option<f64>,
    /// Explicit initial quaternion q1,q2,q3,q4 (scalar last, body relative to equatorial);
    /// replaces α and δ.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub quaternion: Option<Vec<f64>>,
    /// Explicit initial body rates p,q,r (rad/s); replaces the spin rate.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub body_rates_rad_s: Option<Vec<f64>>,
    /// Start epoch: YYYY-MM-DD (00:00 UTC), YYYY-MM-DDTHH:MM:SS (UTC) or RFC 3339
    /// (1993-08-31T00:00:00Z, 1993-08-31T02:00:00+02:00); default: the satellite's
    /// reference epoch.
    #[arg(long)]
    pub epoch: Option<String>,
    /// True anomaly ν at the start (deg); default: the reference mean anomaly (perigee).
    #[arg(long, allow_hyphen_values = true)]
    pub true_anomaly_deg: Option<f64>,
    /// Dipole strength: igrf (the epoch's) or wertz (seed 000's 7.943e15 Wb·m).
    #[arg(long, value_enum, default_value_t = DipoleStrengthArg::Igrf)]
    pub dipole_strength: DipoleStrengthArg,
    /// The progress bar on stderr.
    #[command(flatten)]
    pub progress: super::progress::ProgressArgs,
}

impl Default for SimulateArgs {
    fn default() -> Self {
        Self {
            satellite: "SCD1".into(),
            data: super::source::DataArgs::default(),
            duration_s: 3000.0,
            output_step_s: 300.0,
            torque: TorqueArg::Both,
            rtol: 1e-12,
            atol: 1e-14,
            format: FormatArg::Table,
            initial: InitialArg::Table01,
            eddy_coefficient: None,
            allow_negative_eddy: false,
            spin_rate_rpm: None,
            alpha_deg: None,
            delta_deg: None,
            quaternion: None,
            body_rates_rad_s: None,
            epoch: None,
            true_anomaly_deg: None,
            dipole_strength: DipoleStrengthArg::Igrf,
            progress: super::progress::ProgressArgs::default(),
        }
    }
}

impl SimulateArgs {
    /// The library spec of these arguments (the satellite is named separately).
    pub fn spec(&self) -> anyhow::Result<SimulationSpec> {
        let quaternion = match &self.quaternion {
            None => None,
            Some(v) if v.len() == 4 => Some([v[0], v[1], v[2], v[3]]),
            Some(v) => {
                return Err(UsageError(format!(
                    "--quaternion needs 4 comma-separated values q1,q2,q3,q4, got {}",
                    v.len()
                ))
                .into());
            }
        };
        let body_rates_rad_s = match &self.body_rates_rad_s {
            None => None,
            Some(v) if v.len() == 3 => Some([v[0], v[1], v[2]]),
            Some(v) => {
                return Err(UsageError(format!(
                    "--body-rates-rad-s needs 3 comma-separated values p,q,r, got {}",
                    v.len()
                ))
                .into());
            }
        };
        let epoch = self
            .epoch
            .as_deref()
            .map(parse_epoch)
            .transpose()
            .map_err(cli_error)?;
        Ok(SimulationSpec {
            duration_s: self.duration_s,
            output_step_s: self.output_step_s,
            torque: match self.torque {
                TorqueArg::Both => TorqueSelection::Both,
                TorqueArg::Eddy => TorqueSelection::Eddy,
                TorqueArg::None => TorqueSelection::None,
            },
            rtol: self.rtol,
            atol: self.atol,
            initial: match self.initial {
                InitialArg::Table01 => InitialPreset::Table01,
                InitialArg::SeedTables => InitialPreset::SeedTables,
            },
            eddy_coefficient_m4_ohm: self.eddy_coefficient,
            allow_negative_eddy: self.allow_negative_eddy,
            spin_rate_rpm: self.spin_rate_rpm,
            alpha_deg: self.alpha_deg,
            delta_deg: self.delta_deg,
            quaternion,
            body_rates_rad_s,
            epoch,
            true_anomaly_deg: self.true_anomaly_deg,
            dipole_strength: match self.dipole_strength {
                DipoleStrengthArg::Igrf => DipoleStrength::Igrf,
                DipoleStrengthArg::Wertz => DipoleStrength::Wertz,
            },
        })
    }
}

/// A simulation error in the command line's words (the flag instead of the field).
fn cli_error(e: SimulationError) -> anyhow::Error {
    match e {
        SimulationError::Invalid { field, message } => {
            let flag = match field {
                "eddy_coefficient_m4_ohm" => "eddy-coefficient".to_string(),
                other => other.replace('_', "-"),
            };
            // The integration's own flags are the command line's alone; the other fields
            // may come from the satellite's data (its epoch, inertia, elements).
            if matches!(field, "duration_s" | "output_step_s" | "rtol" | "atol") {
                UsageError(format!("--{flag}: {message}")).into()
            } else {
                anyhow::anyhow!("--{flag}: {message}")
            }
        }
        other => anyhow::Error::from(other),
    }
}

/// Builds the simulation of `args` (defaults, presets and overrides, converted to SI).
pub fn build_config(args: &SimulateArgs) -> anyhow::Result<(SimulationConfig, SimulationInputs)> {
    let spec = args.spec()?;
    let sat = satellite(args)?;
    crate::simulation::build_config(&sat, &spec).map_err(cli_error)
}

/// The satellite of `args`: bundled, the database's or the satellite file's.
fn satellite(args: &SimulateArgs) -> anyhow::Result<crate::domain::Satellite> {
    if args.data.records.is_some() {
        return Err(UsageError(
            "--records: simulate takes no records (its initial state is a preset or --alpha-deg, --delta-deg, --spin-rate-rpm)".into(),
        )
        .into());
    }
    Ok(args.data.load(&args.satellite, false)?.satellite)
}

fn values(c: &Option<EdgeColumns>) -> Option<[f64; 10]> {
    c.as_ref().map(EdgeColumns::values)
}

/// Writes a finished simulation in `format`.
pub fn write_result(
    out: &mut dyn Write,
    format: FormatArg,
    output: &SimulationOutput,
) -> anyhow::Result<()> {
    let report = output.report();
    let inputs = &report.inputs;
    let first = report.rows.first().context("no output rows")?;
    let mut prefixes = Vec::new();
    if first.free.is_some() {
        prefixes.push("free");
    }
    if first.eddy.is_some() {
        prefixes.push("eddy");
    }
    if first.diff.is_some() {
        prefixes.push("diff");
    }
    let row_values = |row: &crate::simulation::ReportRow| -> Vec<[f64; 10]> {
        [values(&row.free), values(&row.eddy), values(&row.diff)]
            .into_iter()
            .flatten()
            .collect()
    };
    match format {
        FormatArg::Csv => {
            let mut w = csv::Writer::from_writer(out);
            let mut header = vec!["t_s".to_string()];
            for p in &prefixes {
                header.extend(RUN_COLUMNS.iter().map(|c| format!("{p}_{c}")));
            }
            w.write_record(&header)?;
            for row in &report.rows {
                let mut rec = vec![format!("{}", row.t_s)];
                for vals in row_values(row) {
                    rec.extend(vals.iter().map(|x| format!("{x:.17e}")));
                }
                w.write_record(&rec)?;
            }
            w.flush()?;
        }
        FormatArg::Json => {
            serde_json::to_writer_pretty(&mut *out, &report)?;
            writeln!(out)?;
        }
        FormatArg::Table => {
            writeln!(
                out,
                "# {} from {} UTC, α = {:.4}°, δ = {:.4}°, W = {:.6} rad/s, P = {} m⁴/Ω, ν0 = {:.3}°, rtol = {:e}, atol = {:e}",
                inputs.satellite,
                inputs.epoch_utc,
                inputs.alpha_deg,
                inputs.delta_deg,
                inputs.spin_rate_rad_s,
                inputs.eddy_coefficient_m4_ohm,
                inputs.true_anomaly_deg,
                inputs.rtol,
                inputs.atol
            )?;
            writeln!(
                out,
                "# dipole: K = {:.4e} T·m³, tilt {:.3}°, pole longitude {:.3}° E",
                inputs.dipole_strength_t_m3,
                inputs.dipole_tilt_deg,
                inputs.dipole_pole_longitude_deg
            )?;
            for (k, p) in prefixes.iter().enumerate() {
                writeln!(
                    out,
                    "\n[{p}]{}",
                    if *p == "diff" { " (eddy − free)" } else { "" }
                )?;
                let c = RUN_COLUMNS;
                writeln!(
                    out,
                    "{:>8} {:>13} {:>13} {:>13} {:>13} {:>12} {:>12} {:>14} {:>14} {:>11} {:>11}",
                    "t_s", c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9]
                )?;
                for row in &report.rows {
                    let v = row_values(row)[k];
                    writeln!(
                        out,
                        "{:>8.1} {:>13.9} {:>13.9} {:>13.9} {:>13.9} {:>12.4e} {:>12.4e} {:>14.10} {:>14.10} {:>11.6} {:>11.6}",
                        row.t_s, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]
                    )?;
                }
            }
            for (name, s) in [
                ("free", &output.result.free_stats),
                ("eddy", &output.result.eddy_stats),
            ] {
                if let Some(s) = s {
                    writeln!(
                        out,
                        "# {name}: {} RHS evaluations, {} accepted / {} rejected steps",
                        s.rhs_evaluations, s.accepted_steps, s.rejected_steps
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// Runs `spinaxis simulate`, writing to `out`.
pub fn run_to(args: &SimulateArgs, out: &mut dyn Write) -> anyhow::Result<()> {
    let spec = args.spec()?;
    let sat = satellite(args)?;
    let label = format!("simulating {}", sat.name);
    let output = super::progress::run_with_progress(args.progress, &label, |work| {
        crate::simulation::run(&sat, &spec, work)
    })
    .map_err(cli_error)?;
    write_result(out, args.format, &output)
}

/// Runs `spinaxis simulate`, writing to standard output.
pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    run_to(&args, &mut lock)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::geomag::WERTZ_DIPOLE_STRENGTH_T_M3;
    use crate::physics::rigid_body::simulate;
    use clap::Parser;
    use nalgebra::Vector3;

    #[derive(Debug, clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: SimulateArgs,
    }

    fn parse(argv: &[&str]) -> Result<SimulateArgs, clap::Error> {
        Cli::try_parse_from(std::iter::once("simulate").chain(argv.iter().copied())).map(|c| c.args)
    }

    #[test]
    fn csv_has_the_documented_columns_and_rows() {
        let args = parse(&[
            "--satellite",
            "SCD1",
            "--duration-s",
            "60",
            "--output-step-s",
            "30",
            "--torque",
            "both",
            "--format",
            "csv",
            "--rtol",
            "1e-10",
        ])
        .unwrap();
        let mut buf = Vec::new();
        run_to(&args, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 31);
        assert_eq!(header[0], "t_s");
        assert_eq!(
            &header[1..11],
            &RUN_COLUMNS
                .map(|c| format!("free_{c}"))
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>()[..]
        );
        assert_eq!(header[11], "eddy_q1");
        assert_eq!(header[30], "diff_delta_deg");
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(
            rows.iter().map(|r| r[0]).collect::<Vec<_>>(),
            vec![0.0, 30.0, 60.0]
        );
        // Table 01 defaults: δ = 77.78°, W = 85.4 rpm; the torque slows the spin.
        assert!((rows[0][10] - 77.78).abs() < 1e-9);
        assert!((rows[0][7] - 85.4 * std::f64::consts::TAU / 60.0).abs() < 1e-12);
        assert!(rows[2][27] < 0.0, "diff_w_rad_s at 60 s: {}", rows[2][27]);
        assert_eq!(
            rows[0][21..31].iter().map(|x| x.abs()).fold(0.0, f64::max),
            0.0
        );
    }

    #[test]
    fn torque_selection_and_formats() {
        let args = parse(&[
            "--duration-s",
            "20",
            "--output-step-s",
            "10",
            "--torque",
            "none",
            "--format",
            "csv",
            "--satellite",
            "scd2",
        ])
        .unwrap();
        let mut buf = Vec::new();
        run_to(&args, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let header = text.lines().next().unwrap();
        assert!(
            header.starts_with("t_s,free_q1")
                && !header.contains("eddy_")
                && !header.contains("diff_")
        );

        let args = parse(&[
            "--duration-s",
            "20",
            "--output-step-s",
            "10",
            "--torque",
            "eddy",
            "--format",
            "json",
            "--initial",
            "seed-tables",
        ])
        .unwrap();
        let mut buf = Vec::new();
        run_to(&args, &mut buf).unwrap();
        let doc: serde_json::Value = serde_json::from_slice(&buf).unwrap();
        assert_eq!(doc["rows"].as_array().unwrap().len(), 3);
        assert!(doc["rows"][0]["free"].is_null());
        assert!((doc["inputs"]["delta_deg"].as_f64().unwrap() - 63.70).abs() < 1e-9);
        assert!(doc["stats"]["eddy"]["rhs_evaluations"].as_u64().unwrap() > 0);

        let args = parse(&["--duration-s", "10", "--output-step-s", "10"]).unwrap();
        let mut buf = Vec::new();
        run_to(&args, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(
            text.contains("[free]")
                && text.contains("[diff] (eddy − free)")
                && text.contains("RHS evaluations")
        );
    }

    #[test]
    fn overrides_are_applied() {
        let args = parse(&[
            "--satellite",
            "SCD2",
            "--alpha-deg",
            "10",
            "--delta-deg",
            "-20",
            "--spin-rate-rpm",
            "30",
            "--eddy-coefficient",
            "100",
            "--epoch",
            "2002-03-12T06:30:00",
            "--true-anomaly-deg",
            "90",
            "--dipole-strength",
            "wertz",
        ])
        .unwrap();
        let (config, inputs) = build_config(&args).unwrap();
        assert!((inputs.alpha_deg - 10.0).abs() < 1e-9 && (inputs.delta_deg + 20.0).abs() < 1e-9);
        assert!((config.initial.omega_body_rad_s.z - std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(config.eddy.coefficient_m4_ohm(), 100.0);
        assert_eq!(inputs.epoch_utc, "2002-03-12T06:30:00.000");
        assert!((inputs.true_anomaly_deg - 90.0).abs() < 1e-9);
        assert_eq!(inputs.dipole_strength_t_m3, WERTZ_DIPOLE_STRENGTH_T_M3);

        let args = parse(&[
            "--quaternion",
            "0,0,0.6,0.8",
            "--body-rates-rad-s",
            "0.01,0,3",
        ])
        .unwrap();
        let (config, _) = build_config(&args).unwrap();
        assert_eq!(config.initial.attitude.to_array(), [0.0, 0.0, 0.6, 0.8]);
        assert_eq!(
            config.initial.omega_body_rad_s,
            Vector3::new(0.01, 0.0, 3.0)
        );
    }

    /// An RFC 3339 epoch with an offset is the same instant in UTC.
    #[test]
    fn rfc3339_epoch_with_offset_is_converted_to_utc() {
        for epoch in [
            "2002-03-12T06:30:00Z",
            "2002-03-12T08:30:00+02:00",
            "2002-03-12T03:30:00-03:00",
        ] {
            let args = parse(&["--satellite", "SCD2", "--epoch", epoch]).unwrap();
            let (_, inputs) = build_config(&args).unwrap();
            assert_eq!(inputs.epoch_utc, "2002-03-12T06:30:00.000", "{epoch}");
        }
    }

    #[test]
    fn bad_arguments_give_one_line_errors() {
        for argv in [
            &["--satellite", "SCD9"][..],
            &["--eddy-coefficient", "-326.68"],
            &["--duration-s", "-5"],
            &["--output-step-s", "0"],
            &["--rtol", "0"],
            &["--epoch", "yesterday"],
            &["--epoch", "1993-08-31T00:00:00+25:00"],
            &["--delta-deg", "95"],
            &["--quaternion", "1,2"],
            &["--epoch", "1890-01-01"], // before the IGRF table (1900–2030)
        ] {
            let args = parse(argv).unwrap();
            let err = build_config(&args)
                .and_then(|(c, _)| {
                    simulate(&c, &crate::work::Work::new()).map_err(anyhow::Error::from)
                })
                .unwrap_err();
            let msg = format!("{err:#}");
            assert!(!msg.contains('\n'), "{argv:?}: {msg}");
            assert!(!msg.is_empty());
        }
        // Past the bound of a satellite's own P, named by the flag and the limit (not
        // the integrator's words).
        for p in ["1e300", "1e12"] {
            let args = parse(&["--eddy-coefficient", p, "--duration-s", "10"]).unwrap();
            let msg = format!("{:#}", build_config(&args).unwrap_err());
            assert!(
                msg.starts_with("--eddy-coefficient:") && msg.contains("1e5"),
                "{p}: {msg}"
            );
        }
        assert!(parse(&["--torque", "magic"]).is_err());
        assert!(parse(&["--duration-s", "abc"]).is_err());
        // A negative P is accepted only when asked for.
        let args = parse(&[
            "--eddy-coefficient",
            "-326.68",
            "--allow-negative-eddy",
            "--duration-s",
            "1",
            "--output-step-s",
            "1",
        ])
        .unwrap();
        assert!(build_config(&args).is_ok());
    }
}
