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
//! fitted on any of them — see [`crate::evaluate`].

pub mod filter;
pub mod lm;
pub mod spin_rate;

use crate::domain::{DailyRecord, Satellite};
use crate::physics::frames::unit_vector_from_ra_dec;
use crate::physics::igrf::{IgrfError, IgrfModel, decimal_year_from_jd};
use crate::physics::orbit::KeplerElements;
use crate::physics::spin_averaged::{
    IntegratorSettings, SpinAveragedError, SpinAveragedPropagator,
};
use crate::physics::time::{Epoch, SECONDS_PER_DAY};
use crate::physics::torques::SpinState;
use crate::physics::torques::spin_averaged::{
    EddyTorque, GravityGradientTorque, ResidualDipoleTorque, SatelliteFrameBiasTorque,
    SolarRadiationTorque, SpinAveragedTorque,
};
use crate::units::{epoch_of_date, epoch_of_datetime, rad_s_from_rpm, rpm_from_rad_s};
use crate::work::{Cancelled, Work};
use chrono::NaiveDate;
use lm::{LmError, LmOptions, levenberg_marquardt};
use nalgebra::{DVector, Vector3};
use serde::Serialize;
use spin_rate::{RateResidual, SpinRateCorrection};
use thiserror::Error;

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
    /// A prediction step of the sequential estimator gave a state that is not finite (a
    /// NaN or infinite mean, covariance or likelihood): the step failed.
    #[error("the filter's {what} on {date} is not finite")]
    NonFinite {
        /// What is not finite (mean, covariance, likelihood).
        what: &'static str,
        /// The date of the step's end.
        date: NaiveDate,
    },
    /// The estimation was cancelled through its [`Work`] handle.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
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

/// The spin state (SI) of a record.
pub fn record_state(r: &DailyRecord) -> SpinState {
    SpinState {
        alpha_rad: r.alpha_deg.to_radians(),
        delta_rad: r.delta_deg.to_radians(),
        spin_rate_rad_s: rad_s_from_rpm(r.w_rpm),
    }
}

/// The physical model of one satellite for the spin-averaged propagator.
#[derive(Debug, Clone)]
pub struct SatelliteModel {
    /// Satellite name.
    pub name: String,
    /// Principal inertias I_x, I_y, I_z (kg·m²).
    pub inertia_kg_m2: [f64; 3],
    /// Reference orbital elements (J2-propagated to every instant before the first of
    /// [`Self::orbit_days`]).
    pub orbit: KeplerElements,
    /// Epoch of the reference elements.
    pub orbit_epoch: Epoch,
    /// The orbit of the days whose records carry elements (their own, or an element
    /// set's propagated by SGP4 to the day: [`crate::elements::fill_records`]), as the
    /// osculating elements at 00:00 UTC of each day, by date. A propagation from an
    /// instant takes the latest of them at or before it, J2-propagated from its day
    /// ([`Self::orbit_at`]); the reference elements only before the first.
    pub orbit_days: Vec<(Epoch, KeplerElements)>,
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
        let orbit = el.to_kepler();
        orbit.validate().map_err(|e| EstimateError::Satellite {
            name: sat.name.clone(),
            reason: e.to_string(),
        })?;
        let orbit_epoch = epoch_of_datetime(&sat.reference_epoch);
        Ok(Self {
            name: sat.name.clone(),
            inertia_kg_m2: sat.inertia_kg_m2,
            orbit,
            orbit_epoch,
            orbit_days: Vec::new(),
            igrf,
            field_degree,
            settings: IntegratorSettings::default(),
            prior_eddy_m4_ohm: sat.eddy_coefficient_m4_ohm.abs(),
        })
    }

    /// This model with the orbit of every record of `records` that carries elements
    /// ([`Self::orbit_days`]); records without elements leave the orbit as it was.
    pub fn with_orbit_records(mut self, records: &[DailyRecord]) -> Result<Self, EstimateError> {
        let mut days = Vec::new();
        for r in records {
            let Some(el) = &r.elements else { continue };
            let orbit = el.to_kepler();
            orbit.validate().map_err(|e| EstimateError::Satellite {
                name: self.name.clone(),
                reason: format!("the orbital elements of the record of {}: {e}", r.date),
            })?;
            days.push((r.date, orbit));
        }
        days.sort_by_key(|(date, _)| *date);
        days.dedup_by_key(|(date, _)| *date);
        self.orbit_days = days
            .into_iter()
            .map(|(date, orbit)| (epoch_of_date(date), orbit))
            .collect();
        Ok(self)
    }

    /// The orbit a propagation from `epoch` starts from, with its epoch: the latest of
    /// [`Self::orbit_days`] at or before `epoch`, else the reference elements.
    pub fn orbit_at(&self, epoch: Epoch) -> (KeplerElements, Epoch) {
        self.orbit_days
            .iter()
            .rev()
            .find(|(day, _)| epoch.seconds_since(*day) >= 0.0)
            .map_or((self.orbit, self.orbit_epoch), |(day, orbit)| {
                (*orbit, *day)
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
        if params.solar_radiation_n_m != 0.0 {
            torques.push(Box::new(SolarRadiationTorque {
                coefficient_n_m: params.solar_radiation_n_m,
            }));
        }
        if params.bias_sat_n_m != [0.0; 3] {
            torques.push(Box::new(SatelliteFrameBiasTorque {
                torque_sat_n_m: Vector3::from(params.bias_sat_n_m),
            }));
        }
        let (orbit, orbit_epoch) = self.orbit_at(epoch);
        Ok(SpinAveragedPropagator {
            axial_inertia_kg_m2: iz,
            orbit,
            orbit_epoch,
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
        state: SpinState,
        dates: &[NaiveDate],
    ) -> Result<Vec<SpinState>, EstimateError> {
        let t0 = epoch_of_date(start);
        let offsets: Vec<f64> = dates
            .iter()
            .map(|d| (*d - start).num_days() as f64 * SECONDS_PER_DAY)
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
    /// Solar-radiation torque coefficient κ = P☉ C_R A d (N·m)
    /// ([`crate::physics::torques::solar_radiation`]); 0 = not modelled.
    pub solar_radiation_n_m: f64,
}

impl TorqueParameters {
    /// No torque: every parameter zero (the reference trajectory of the filter's
    /// variational equations, whose parameters enter as terms of their own).
    pub const NONE: TorqueParameters = TorqueParameters {
        dipole_z_a_m2: 0.0,
        eddy_m4_ohm: 0.0,
        bias_sat_n_m: [0.0; 3],
        solar_radiation_n_m: 0.0,
    };
}

/// Which parameters a fit estimates (m_z always).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct FitConfig {
    /// Estimate P (else P stays at its a-priori value).
    pub eddy: bool,
    /// Estimate a constant torque bias in the satellite frame, 3 components.
    pub bias: bool,
    /// Estimate the solar-radiation torque coefficient κ.
    pub solar_radiation: bool,
    /// Window length (days before the cutoff) whose record pairs are fitted.
    pub window_days: i64,
    /// Minimum usable pairs.
    pub min_pairs: usize,
    /// Add the short-memory axial-torque correction of [`spin_rate`] (memory chosen by
    /// prequential validation on the window; reset at manoeuvres).
    pub spin_rate_memory: bool,
}

impl Default for FitConfig {
    /// m_z and P over a 14-day window, at least 3 pairs — the configuration chosen
    /// before looking at any evaluation — plus the spin-rate memory of
    /// [`spin_rate`] (added after the first evaluation showed the decay-rate steps; see
    /// docs/torques-estimation.md).
    fn default() -> Self {
        Self {
            eddy: true,
            bias: false,
            solar_radiation: false,
            window_days: 14,
            min_pairs: 3,
            spin_rate_memory: true,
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

/// What an operator is warned of beside estimated parameters: an estimate whose standard
/// error exceeds its magnitude is not determined by the records (`records` names them, e.g.
/// "this window"), and an eddy-current coefficient P below zero is unphysical, since the
/// eddy torque P B × (B × ω) only damps the spin (docs/references.md, ERRATA 6).
pub fn estimate_warnings(estimates: &[Estimate], eddy_m4_ohm: f64, records: &str) -> Vec<String> {
    let mut warnings: Vec<String> = estimates
        .iter()
        .filter(|e| e.standard_error > e.value.abs())
        .map(|e| {
            format!(
                "{} = {:.4e} ± {:.2e} is not determined by {records} (|value| < 1σ)",
                e.name, e.value, e.standard_error
            )
        })
        .collect();
    if eddy_m4_ohm < 0.0 {
        warnings.push(format!(
            "estimated eddy coefficient P = {eddy_m4_ohm:.1} m⁴/Ω is negative (unphysical, ERRATA 6): the spin-rate trend of {records} is not eddy-current decay"
        ));
    }
    warnings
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
    /// The residual of every record pair fitted, predicted − recorded.
    pub residuals: Vec<PairResidual>,
}

/// The residual of one record pair under given parameters: record `start` propagated to
/// `end`, minus record `end` (edge units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairResidual {
    /// First record of the arc the pair belongs to.
    pub arc_start: NaiveDate,
    /// Start record's date.
    pub start: NaiveDate,
    /// End record's date.
    pub end: NaiveDate,
    /// Axis offset along east at the end record (deg).
    pub east_deg: f64,
    /// Axis offset along north (deg).
    pub north_deg: f64,
    /// ΔW (rpm).
    pub d_w_rpm: f64,
}

impl PairResidual {
    /// The spin-rate residual as a rate, recorded − predicted (rpm/day).
    pub fn rate_residual(&self) -> RateResidual {
        let days = (self.end - self.start).num_days().max(1) as f64;
        RateResidual {
            arc_start: self.arc_start,
            end: self.end,
            rate_rpm_per_day: -self.d_w_rpm / days,
        }
    }
}

struct Pair {
    arc_start: NaiveDate,
    start: NaiveDate,
    end: NaiveDate,
    state0: SpinState,
    axis_obs: Vector3<f64>,
    east: Vector3<f64>,
    north: Vector3<f64>,
    w_obs_rad_s: f64,
}

/// The first record of the arc each record belongs to: an attitude-manoeuvre record
/// starts a new arc.
fn arc_starts(recs: &[DailyRecord]) -> Vec<NaiveDate> {
    let mut current = recs.first().map(|r| r.date);
    recs.iter()
        .map(|r| {
            if r.attitude_manoeuvre {
                current = Some(r.date);
            }
            current.unwrap_or(r.date)
        })
        .collect()
}

/// The pairs of consecutive records the fit propagates: those ending inside the window
/// of `window_days` before the history's cutoff, not across a manoeuvre, and spanning at
/// most `window_days` (a record far older than the next one, a date typed a year early
/// say, would otherwise be propagated over its whole gap at every step of the fit).
fn usable_pairs(history: &History, window_days: i64) -> Vec<Pair> {
    let recs = history.records();
    let arcs = arc_starts(recs);
    let earliest = history.cutoff() - chrono::Duration::days(window_days);
    let longest = chrono::Duration::days(window_days);
    recs.windows(2)
        .zip(arcs.iter().skip(1))
        .filter(|(w, _)| {
            !w[1].attitude_manoeuvre
                && w[1].date >= earliest
                && w[1].date > w[0].date
                && w[1].date - w[0].date <= longest
        })
        .map(|(w, arc_start)| {
            let k =
                unit_vector_from_ra_dec(w[1].alpha_deg.to_radians(), w[1].delta_deg.to_radians());
            let east = Vector3::z().cross(&k).normalize();
            let north = k.cross(&east);
            Pair {
                arc_start: *arc_start,
                start: w[0].date,
                end: w[1].date,
                state0: record_state(&w[0]),
                axis_obs: k,
                east,
                north,
                w_obs_rad_s: rad_s_from_rpm(w[1].w_rpm),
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
    // Scales: m_z in A·m², P in 100 m⁴/Ω, bias and κ in µN·m, so that x is O(1).
    const SCALES: [f64; 6] = [1.0, 100.0, 1e-6, 1e-6, 1e-6, 1e-6];

    fn names(&self) -> Vec<(&'static str, usize)> {
        let mut v = vec![("dipole_z_a_m2", 0)];
        if self.config.eddy {
            v.push(("eddy_m4_ohm", 1));
        }
        if self.config.bias {
            v.extend([("bias_x_n_m", 2), ("bias_y_n_m", 3), ("bias_z_n_m", 4)]);
        }
        if self.config.solar_radiation {
            v.push(("solar_radiation_n_m", 5));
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
                5 => p.solar_radiation_n_m = v,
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
                    5 => self.prior.solar_radiation_n_m,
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
        solar_radiation_n_m: 0.0,
    }
}

/// Fits the torque parameters to the record pairs of `history` within the configured
/// window (weighted least squares, Levenberg–Marquardt). The pairs of each evaluation of
/// the residuals are propagated over [`crate::work::compute_threads`] threads (the result
/// does not depend on it). `work` is checked before every pair's propagation; a cancelled
/// fit returns [`EstimateError::Cancelled`].
pub fn fit(
    model: &SatelliteModel,
    history: &History,
    config: &FitConfig,
    work: &Work,
) -> Result<FitResult, EstimateError> {
    work.check()?;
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
    let sw = rad_s_from_rpm(SIGMA_W_RPM);
    // The pairs propagate independently: over the thread budget, in pair order.
    let residuals = |x: &DVector<f64>| -> Result<DVector<f64>, String> {
        let p = layout.params(x);
        let per_pair =
            crate::work::map_parallel(pairs.len(), crate::work::compute_threads(), work, |k| {
                pair_residual_si(model, &p, &pairs[k])
            })
            .map_err(|e: EstimateError| e.to_string())?;
        Ok(DVector::from_iterator(
            3 * pairs.len(),
            per_pair
                .into_iter()
                .flat_map(|[east, north, dw]| [east / sa, north / sa, dw / sw]),
        ))
    };
    let mut options = LmOptions::new(names.len());
    // The model is close to linear in the parameters; steps of 1 % of the scale keep the
    // finite differences far above the integrator's noise (≈ 1e-7 rad per day).
    options.fd_steps = vec![1e-2; names.len()];
    // A relative χ² decrease below 1e-8 moves the estimates by ≪ 1σ.
    options.cost_tolerance = 1e-8;
    let sol = levenberg_marquardt(residuals, layout.x0(), &options);
    work.check()?;
    let sol = sol?;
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
    warnings.extend(estimate_warnings(
        &estimates,
        parameters.eddy_m4_ohm,
        "this window",
    ));
    let n = pairs.len() as f64;
    let (mut ang2, mut w2) = (0.0, 0.0);
    let mut pair_residuals = Vec::with_capacity(pairs.len());
    for (k, pr) in pairs.iter().enumerate() {
        let (east, north, dw) = (
            sol.residuals[3 * k] * sa,
            sol.residuals[3 * k + 1] * sa,
            sol.residuals[3 * k + 2] * sw,
        );
        ang2 += east.powi(2) + north.powi(2);
        w2 += dw.powi(2);
        pair_residuals.push(edge_residual(pr, [east, north, dw]));
    }
    Ok(FitResult {
        parameters,
        estimates,
        pairs: pairs.len(),
        first_date: pairs[0].start,
        last_date: pairs[pairs.len() - 1].end,
        rms_angle_deg: (ang2 / n).sqrt().to_degrees(),
        rms_w_rpm: rpm_from_rad_s((w2 / n).sqrt()),
        iterations: sol.iterations,
        warnings,
        residuals: pair_residuals,
    })
}

/// Residual of one pair in SI: east, north offsets (rad) and ΔW (rad/s), predicted −
/// recorded.
fn pair_residual_si(
    model: &SatelliteModel,
    params: &TorqueParameters,
    pr: &Pair,
) -> Result<[f64; 3], EstimateError> {
    let s = model.predict(params, pr.start, pr.state0, &[pr.end])?;
    let d = s[0].spin_axis_equatorial() - pr.axis_obs;
    Ok([
        d.dot(&pr.east),
        d.dot(&pr.north),
        s[0].spin_rate_rad_s - pr.w_obs_rad_s,
    ])
}

fn edge_residual(pr: &Pair, [east, north, dw]: [f64; 3]) -> PairResidual {
    PairResidual {
        arc_start: pr.arc_start,
        start: pr.start,
        end: pr.end,
        east_deg: east.to_degrees(),
        north_deg: north.to_degrees(),
        d_w_rpm: rpm_from_rad_s(dw),
    }
}

/// The residuals of the window's record pairs under given parameters (used when the fit is
/// refused and the a-priori parameters stand).
pub fn window_residuals(
    model: &SatelliteModel,
    params: &TorqueParameters,
    history: &History,
    window_days: i64,
) -> Result<Vec<PairResidual>, EstimateError> {
    usable_pairs(history, window_days)
        .iter()
        .map(|pr| Ok(edge_residual(pr, pair_residual_si(model, params, pr)?)))
        .collect()
}

/// The parameters a `combined` prediction from the end of a history uses, and how they
/// were obtained.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PreparedParameters {
    /// The parameters to predict with (the fit or the prior, plus the spin-rate
    /// correction as an axial bias torque).
    pub parameters: TorqueParameters,
    /// The fit, when the window determined one.
    pub fit: Option<FitResult>,
    /// Why the fit was refused (the a-priori parameters stand), if it was.
    pub refused: Option<String>,
    /// The spin-rate correction, when enabled.
    pub spin_rate: Option<SpinRateCorrection>,
    /// Last record date any of this used (always before the history's cutoff).
    pub last_date: Option<NaiveDate>,
}

impl PreparedParameters {
    /// One line for run notes: estimates ± σ, refusal, correction, warnings.
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        match (&self.fit, &self.refused) {
            (Some(f), _) => {
                let e: Vec<String> = f
                    .estimates
                    .iter()
                    .map(|e| format!("{} = {:.4e} ± {:.1e}", e.name, e.value, e.standard_error))
                    .collect();
                parts.push(format!("fit on {} record pairs: {}", f.pairs, e.join(", ")));
                if !f.warnings.is_empty() {
                    parts.push(format!("warnings: {}", f.warnings.join("; ")));
                }
            }
            (None, Some(why)) => parts.push(format!("fit refused ({why}); a-priori parameters")),
            (None, None) => parts.push("a-priori parameters".into()),
        }
        if let Some(c) = &self.spin_rate {
            if c.pairs_used > 0 {
                parts.push(format!(
                    "spin-rate memory {} pairs: {:+.4} rpm/day",
                    c.memory_pairs, c.rate_rpm_per_day
                ));
            } else {
                parts.push("no spin-rate correction".into());
            }
        }
        parts.join("; ")
    }
}

/// Fits the parameters on `history` (a-priori parameters when the window cannot determine
/// them) and adds the spin-rate correction of [`spin_rate`] when configured. The one entry
/// point of every `combined` prediction (evaluation, engine, API, nightly jobs).
///
/// `work` cancels the fit ([`EstimateError::Cancelled`]).
pub fn prepare(
    model: &SatelliteModel,
    history: &History,
    config: &FitConfig,
    work: &Work,
) -> Result<PreparedParameters, EstimateError> {
    let (mut parameters, fit_result, refused, residuals) = match fit(model, history, config, work) {
        Ok(f) if f.parameters.dipole_z_a_m2.is_finite() => {
            let r = f.residuals.clone();
            (f.parameters, Some(f), None, Some(r))
        }
        Ok(_) => (
            prior_parameters(model),
            None,
            Some("non-finite estimate".to_string()),
            None,
        ),
        Err(e @ (EstimateError::TooFewObservations { .. } | EstimateError::LeastSquares(_))) => {
            (prior_parameters(model), None, Some(e.to_string()), None)
        }
        Err(e) => return Err(e),
    };
    let spin_rate = if config.spin_rate_memory {
        let residuals = match residuals {
            Some(r) => r,
            None => window_residuals(model, &parameters, history, config.window_days)?,
        };
        let rates: Vec<RateResidual> = residuals.iter().map(PairResidual::rate_residual).collect();
        let current_arc = arc_starts(history.records()).last().copied();
        let c = match current_arc {
            Some(a) => spin_rate::select(&rates, a),
            None => spin_rate::select(&[], history.cutoff()),
        };
        // dW/dt = N_a / I_z (Euler about the spin axis): N_a = I_z · rate.
        let rate_rad_s2 = rad_s_from_rpm(c.rate_rpm_per_day) / SECONDS_PER_DAY;
        parameters.bias_sat_n_m[2] += model.inertia_kg_m2[2] * rate_rad_s2;
        Some(c)
    } else {
        None
    };
    Ok(PreparedParameters {
        parameters,
        last_date: history.last().map(|r| r.date),
        fit: fit_result,
        refused,
        spin_rate,
    })
}

#[cfg(test)]
pub(crate) mod tests;
