//! Estimation of the torque parameters (residual dipole m_z, eddy coefficient P, an
//! optional constant torque bias) from a satellite's record history, by weighted nonlinear
//! least squares (Levenberg–Marquardt, [`lm`]).
//!
//! **Observations.** Each pair of consecutive records (i, j) of the same arc (j is not an
//! attitude-manoeuvre record) is one observation: the spin-averaged model
//! ([`crate::physics::spin_averaged`]) propagates record i's α, δ, W from 00:00 UTC of its
//! date to record j's date, and the residuals are the predicted − recorded axis offset
//! along east and north at record j (rad, divided by σ_angle) and the spin-rate difference
//! (divided by σ_W). A manoeuvre therefore starts a new arc (its jump is never fitted),
//! while the parameters are shared by all arcs in the window.
//!
//! **No look-ahead, structurally.** [`fit`] receives only a [`History`], and a `History`
//! can only be built by [`History::strictly_before`], which drops every record on or
//! after its cutoff date. A prediction scored on days ≥ cutoff therefore cannot have been
//! fitted on any of them — see [`evaluate`].

pub mod evaluate;
pub mod lm;

use crate::domain::{DailyRecord, Satellite};
use crate::physics::frames::unit_vector_from_ra_dec;
use crate::physics::igrf::{IgrfError, IgrfModel, decimal_year_from_jd};
use crate::physics::orbit::KeplerElements;
use crate::physics::spin_averaged::{
    EddyTorque, GravityGradientTorque, IntegratorSettings, ResidualDipoleTorque,
    SatelliteFrameBiasTorque, SpinAveragedError, SpinAveragedPropagator, SpinAveragedTorque,
    SpinAxisState,
};
use crate::physics::time::Epoch;
use chrono::{Datelike, NaiveDate, Timelike};
use lm::{LmError, LmOptions, levenberg_marquardt};
use nalgebra::{DVector, Vector3};
use serde::Serialize;
use thiserror::Error;

/// rpm → rad/s.
pub const RPM_TO_RAD_S: f64 = std::f64::consts::TAU / 60.0;

/// Errors of the estimation layer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EstimateError {
    /// Geomagnetic model failure (e.g. epoch outside the IGRF table).
    #[error("field model: {0}")]
    Field(#[from] IgrfError),
    /// Propagation failure.
    #[error("propagation: {0}")]
    Propagation(#[from] SpinAveragedError),
    /// The window holds too few usable record pairs.
    #[error(
        "the fit window holds {pairs} usable record pairs; at least {needed} are needed for {parameters} parameters"
    )]
    TooFewObservations {
        /// Usable pairs found.
        pairs: usize,
        /// Pairs required.
        needed: usize,
        /// Parameters to fit.
        parameters: usize,
    },
    /// The solver failed or the parameters cannot be separated by the data.
    #[error("least squares: {0}")]
    LeastSquares(#[from] LmError),
    /// Invalid satellite data.
    #[error("satellite {name}: {reason}")]
    Satellite {
        /// Satellite name.
        name: String,
        /// What is wrong.
        reason: String,
    },
}

/// The records of one satellite strictly before a cutoff date — the only thing a fit may
/// see. There is no other constructor.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    records: Vec<DailyRecord>,
    cutoff: NaiveDate,
}

impl History {
    /// The records dated strictly before `cutoff`, in date order.
    pub fn strictly_before(records: &[DailyRecord], cutoff: NaiveDate) -> Self {
        let mut kept: Vec<DailyRecord> = records
            .iter()
            .filter(|r| r.date < cutoff)
            .cloned()
            .collect();
        kept.sort_by_key(|r| r.date);
        Self {
            records: kept,
            cutoff,
        }
    }

    /// The retained records (all dated before [`Self::cutoff`]).
    pub fn records(&self) -> &[DailyRecord] {
        &self.records
    }

    /// The cutoff: no record on or after this date is present.
    pub fn cutoff(&self) -> NaiveDate {
        self.cutoff
    }

    /// The latest record, if any.
    pub fn last(&self) -> Option<&DailyRecord> {
        self.records.last()
    }
}

/// Epoch of 00:00 UTC of a calendar date.
pub fn epoch_of_date(date: NaiveDate) -> Epoch {
    Epoch::from_gregorian_utc(date.year(), date.month(), date.day(), 0, 0, 0.0)
}

/// The spin state (SI) of a record.
pub fn record_state(r: &DailyRecord) -> SpinAxisState {
    SpinAxisState {
        alpha_rad: r.alpha_deg.to_radians(),
        delta_rad: r.delta_deg.to_radians(),
        w_rad_s: r.w_rpm * RPM_TO_RAD_S,
    }
}

/// The physical model of one satellite for the spin-averaged propagator.
#[derive(Debug, Clone)]
pub struct SatelliteModel {
    /// Satellite name.
    pub name: String,
    /// Principal inertias I_x, I_y, I_z (kg·m²).
    pub inertia_kg_m2: [f64; 3],
    /// Reference orbital elements (J2-propagated to every instant).
    pub orbit: KeplerElements,
    /// Epoch of the reference elements.
    pub orbit_epoch: Epoch,
    /// The IGRF coefficient table.
    pub igrf: IgrfModel,
    /// Degree of the field synthesis (13 = full IGRF, 1 = tilted dipole).
    pub field_degree: usize,
    /// Integrator settings.
    pub settings: IntegratorSettings,
    /// A-priori eddy coefficient (m⁴/Ω) used when no fit is possible (seed 000 Table 01,
    /// magnitude per ERRATA 6).
    pub prior_eddy_m4_ohm: f64,
}

impl SatelliteModel {
    /// From the bundled satellite parameters (degrees → radians here, once).
    pub fn from_satellite(
        sat: &Satellite,
        igrf: IgrfModel,
        field_degree: usize,
    ) -> Result<Self, EstimateError> {
        let el = &sat.reference_elements;
        let orbit = KeplerElements {
            a_m: el.a_m,
            e: el.e,
            i_rad: el.i_deg.to_radians(),
            raan_rad: el.raan_deg.to_radians(),
            argp_rad: el.argp_deg.to_radians(),
            mean_anomaly_rad: el.mean_anomaly_deg.to_radians(),
        };
        orbit.validate().map_err(|e| EstimateError::Satellite {
            name: sat.name.clone(),
            reason: e.to_string(),
        })?;
        let t = sat.reference_epoch;
        let orbit_epoch = Epoch::from_gregorian_utc(
            t.year(),
            t.month(),
            t.day(),
            t.hour(),
            t.minute(),
            f64::from(t.second()) + f64::from(t.nanosecond()) * 1e-9,
        );
        Ok(Self {
            name: sat.name.clone(),
            inertia_kg_m2: sat.inertia_kg_m2,
            orbit,
            orbit_epoch,
            igrf,
            field_degree,
            settings: IntegratorSettings::default(),
            prior_eddy_m4_ohm: sat.eddy_coefficient_m4_ohm.abs(),
        })
    }

    /// The propagator with the given parameters, field coefficients at `epoch`.
    pub fn propagator(
        &self,
        params: &TorqueParameters,
        epoch: Epoch,
    ) -> Result<SpinAveragedPropagator, EstimateError> {
        let [ix, iy, iz] = self.inertia_kg_m2;
        let field = self
            .igrf
            .at_year(decimal_year_from_jd(epoch.jd_utc()), self.field_degree)?;
        let mut torques: Vec<Box<dyn SpinAveragedTorque>> = vec![
            Box::new(ResidualDipoleTorque {
                dipole_along_axis_a_m2: params.dipole_z_a_m2,
            }),
            Box::new(EddyTorque {
                coefficient_m4_ohm: params.eddy_m4_ohm,
            }),
            Box::new(GravityGradientTorque {
                transverse_inertia_kg_m2: 0.5 * (ix + iy),
                axial_inertia_kg_m2: iz,
            }),
        ];
        if params.bias_sat_n_m != [0.0; 3] {
            torques.push(Box::new(SatelliteFrameBiasTorque {
                torque_sat_n_m: Vector3::from(params.bias_sat_n_m),
            }));
        }
        Ok(SpinAveragedPropagator {
            axial_inertia_kg_m2: iz,
            orbit: self.orbit,
            orbit_epoch: self.orbit_epoch,
            field: Some(field),
            torques,
            settings: self.settings,
        })
    }

    /// Propagates a state from 00:00 UTC of `start` to 00:00 UTC of each date in `dates`
    /// (all after `start`, increasing).
    pub fn predict(
        &self,
        params: &TorqueParameters,
        start: NaiveDate,
        state: SpinAxisState,
        dates: &[NaiveDate],
    ) -> Result<Vec<SpinAxisState>, EstimateError> {
        let t0 = epoch_of_date(start);
        let offsets: Vec<f64> = dates
            .iter()
            .map(|d| (*d - start).num_days() as f64 * 86_400.0)
            .collect();
        Ok(self
            .propagator(params, t0)?
            .propagate(t0, state, &offsets)?
            .states)
    }
}

/// The torque parameters of the `combined` model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TorqueParameters {
    /// Residual dipole along the spin axis m_z (A·m²).
    pub dipole_z_a_m2: f64,
    /// Eddy-current coefficient P (m⁴/Ω).
    pub eddy_m4_ohm: f64,
    /// Constant torque bias (N·m) in the satellite frame (î, ĵ, k̂).
    pub bias_sat_n_m: [f64; 3],
}

/// Which parameters a fit estimates (m_z always).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct FitConfig {
    /// Estimate P (else P stays at its a-priori value).
    pub eddy: bool,
    /// Estimate a constant torque bias in the satellite frame, 3 components.
    pub bias: bool,
    /// Window length (days before the cutoff) whose record pairs are fitted.
    pub window_days: i64,
    /// Minimum usable pairs.
    pub min_pairs: usize,
}

impl Default for FitConfig {
    /// m_z and P over a 14-day window, at least 3 pairs — the configuration,
    /// chosen before looking at any evaluation.
    fn default() -> Self {
        Self {
            eddy: true,
            bias: false,
            window_days: 14,
            min_pairs: 3,
        }
    }
}

/// Observation weights: σ of the axis offset components and of the spin rate. Only their
/// ratio matters for the estimates; standard errors are rescaled by the a-posteriori
/// variance factor.
pub const SIGMA_ANGLE_DEG: f64 = 0.02;
/// σ of the spin rate (rpm).
pub const SIGMA_W_RPM: f64 = 0.01;

/// One estimated parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Name with unit suffix.
    pub name: &'static str,
    /// Value.
    pub value: f64,
    /// Standard error.
    pub standard_error: f64,
}

/// The outcome of a fit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitResult {
    /// The parameters to predict with.
    pub parameters: TorqueParameters,
    /// The estimated ones with standard errors.
    pub estimates: Vec<Estimate>,
    /// Record pairs used.
    pub pairs: usize,
    /// First and last date of the records used.
    pub first_date: NaiveDate,
    /// Last record date used (always before the history's cutoff).
    pub last_date: NaiveDate,
    /// RMS of the axis-offset residuals (deg).
    pub rms_angle_deg: f64,
    /// RMS of the spin-rate residuals (rpm).
    pub rms_w_rpm: f64,
    /// Levenberg–Marquardt iterations.
    pub iterations: usize,
    /// Warnings (poorly determined parameters, non-convergence, unphysical signs).
    pub warnings: Vec<String>,
}

struct Pair {
    start: NaiveDate,
    end: NaiveDate,
    state0: SpinAxisState,
    axis_obs: Vector3<f64>,
    east: Vector3<f64>,
    north: Vector3<f64>,
    w_obs_rad_s: f64,
}

fn usable_pairs(history: &History, window_days: i64) -> Vec<Pair> {
    let recs = history.records();
    let earliest = history.cutoff() - chrono::Duration::days(window_days);
    recs.windows(2)
        .filter(|w| !w[1].attitude_manoeuvre && w[1].date >= earliest && w[1].date > w[0].date)
        .map(|w| {
            let k =
                unit_vector_from_ra_dec(w[1].alpha_deg.to_radians(), w[1].delta_deg.to_radians());
            let east = Vector3::z().cross(&k).normalize();
            let north = k.cross(&east);
            Pair {
                start: w[0].date,
                end: w[1].date,
                state0: record_state(&w[0]),
                axis_obs: k,
                east,
                north,
                w_obs_rad_s: w[1].w_rpm * RPM_TO_RAD_S,
            }
        })
        .collect()
}

/// Parameter layout: scaled unknowns x → physical parameters.
struct Layout {
    config: FitConfig,
    prior: TorqueParameters,
}

impl Layout {
    // Scales: m_z in A·m², P in 100 m⁴/Ω, bias in µN·m, so that x is O(1).
    const SCALES: [f64; 5] = [1.0, 100.0, 1e-6, 1e-6, 1e-6];

    fn names(&self) -> Vec<(&'static str, usize)> {
        let mut v = vec![("dipole_z_a_m2", 0)];
        if self.config.eddy {
            v.push(("eddy_m4_ohm", 1));
        }
        if self.config.bias {
            v.extend([("bias_x_n_m", 2), ("bias_y_n_m", 3), ("bias_z_n_m", 4)]);
        }
        v
    }

    fn params(&self, x: &DVector<f64>) -> TorqueParameters {
        let mut p = self.prior;
        for (k, (_, slot)) in self.names().iter().enumerate() {
            let v = x[k] * Self::SCALES[*slot];
            match slot {
                0 => p.dipole_z_a_m2 = v,
                1 => p.eddy_m4_ohm = v,
                s => p.bias_sat_n_m[s - 2] = v,
            }
        }
        p
    }

    fn x0(&self) -> DVector<f64> {
        let names = self.names();
        DVector::from_iterator(
            names.len(),
            names.iter().map(|(_, slot)| {
                let v = match slot {
                    0 => self.prior.dipole_z_a_m2,
                    1 => self.prior.eddy_m4_ohm,
                    s => self.prior.bias_sat_n_m[s - 2],
                };
                v / Self::SCALES[*slot]
            }),
        )
    }
}

/// The a-priori parameters of a satellite: no residual dipole, P from seed 000 Table 01
/// (|P|, ERRATA 6), no bias.
pub fn prior_parameters(model: &SatelliteModel) -> TorqueParameters {
    TorqueParameters {
        dipole_z_a_m2: 0.0,
        eddy_m4_ohm: model.prior_eddy_m4_ohm,
        bias_sat_n_m: [0.0; 3],
    }
}

/// Fits the torque parameters to the record pairs of `history` within the configured
/// window (weighted least squares, Levenberg–Marquardt).
pub fn fit(
    model: &SatelliteModel,
    history: &History,
    config: &FitConfig,
) -> Result<FitResult, EstimateError> {
    let pairs = usable_pairs(history, config.window_days);
    let layout = Layout {
        config: *config,
        prior: prior_parameters(model),
    };
    let names = layout.names();
    let needed = config.min_pairs.max(names.len().div_ceil(3));
    if pairs.len() < needed {
        return Err(EstimateError::TooFewObservations {
            pairs: pairs.len(),
            needed,
            parameters: names.len(),
        });
    }
    let sa = SIGMA_ANGLE_DEG.to_radians();
    let sw = SIGMA_W_RPM * RPM_TO_RAD_S;
    let residuals = |x: &DVector<f64>| -> Result<DVector<f64>, String> {
        let p = layout.params(x);
        let mut out = Vec::with_capacity(3 * pairs.len());
        for pr in &pairs {
            let s = model
                .predict(&p, pr.start, pr.state0, &[pr.end])
                .map_err(|e| e.to_string())?;
            let k = s[0].axis();
            let d = k - pr.axis_obs;
            out.push(d.dot(&pr.east) / sa);
            out.push(d.dot(&pr.north) / sa);
            out.push((s[0].w_rad_s - pr.w_obs_rad_s) / sw);
        }
        Ok(DVector::from_vec(out))
    };
    let mut options = LmOptions::new(names.len());
    // The model is close to linear in the parameters; steps of 1 % of the scale keep the
    // finite differences far above the integrator's noise (≈ 1e-7 rad per day).
    options.fd_steps = vec![1e-2; names.len()];
    // A relative χ² decrease below 1e-8 moves the estimates by ≪ 1σ.
    options.cost_tolerance = 1e-8;
    let sol = levenberg_marquardt(residuals, layout.x0(), &options)?;
    let parameters = layout.params(&sol.x);
    let estimates: Vec<Estimate> = names
        .iter()
        .enumerate()
        .map(|(k, (name, slot))| Estimate {
            name,
            value: sol.x[k] * Layout::SCALES[*slot],
            standard_error: sol.standard_errors[k] * Layout::SCALES[*slot],
        })
        .collect();
    let mut warnings = Vec::new();
    if !sol.converged {
        warnings.push(format!(
            "least squares did not converge in {} iterations",
            sol.iterations
        ));
    }
    for e in &estimates {
        if e.standard_error > e.value.abs() {
            warnings.push(format!(
                "{} = {:.4e} ± {:.2e} is not determined by this window (|value| < 1σ)",
                e.name, e.value, e.standard_error
            ));
        }
    }
    if parameters.eddy_m4_ohm < 0.0 {
        warnings.push(format!(
            "estimated eddy coefficient P = {:.1} m⁴/Ω is negative (unphysical, ERRATA 6): the window's spin-rate trend is not eddy-current decay",
            parameters.eddy_m4_ohm
        ));
    }
    let n = pairs.len() as f64;
    let (mut ang2, mut w2) = (0.0, 0.0);
    for k in 0..pairs.len() {
        ang2 += (sol.residuals[3 * k] * sa).powi(2) + (sol.residuals[3 * k + 1] * sa).powi(2);
        w2 += (sol.residuals[3 * k + 2] * sw).powi(2);
    }
    Ok(FitResult {
        parameters,
        estimates,
        pairs: pairs.len(),
        first_date: pairs[0].start,
        last_date: pairs[pairs.len() - 1].end,
        rms_angle_deg: (ang2 / n).sqrt().to_degrees(),
        rms_w_rpm: (w2 / n).sqrt() / RPM_TO_RAD_S,
        iterations: sol.iterations,
        warnings,
    })
}

#[cfg(test)]
mod tests;
