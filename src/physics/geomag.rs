//! The geomagnetic field as a tilted, Earth-centred dipole (seed 000 §3.1–3.3,
//! eqs. 12–39), with the dipole taken from the IGRF degree-1 coefficients of the epoch.
//!
//! Model (seed 000 eq. 21, with ERRATA 3):
//!
//! ```text
//! B = K / r³ · [ k̂_m − 3 (î_s · k̂_m) î_s ]        (T, with r in m)
//! ```
//!
//! where î_s is the unit radius vector of the satellite, k̂_m the unit vector towards the
//! **northern** geomagnetic pole, and K = R³·H₀ the dipole strength (T·m³ = Wb·m).
//! ERRATA 3: the report's "ℓ/(4πμ₀)" is a unit slip (the value it uses, 7.943×10¹⁵ Wb·m, is
//! Wertz's R³H₀ for the 1975 field) and eq. (16) carries a stray r²; eq. (21) is right.
//!
//! ERRATA 4: the report does not give the dipole orientation. Here it comes from the IGRF
//! degree-1 coefficients (g₁⁰, g₁¹, h₁¹) of the epoch, linearly interpolated between the
//! 5-year models of the bundled IGRF-14 table (`data/igrf14.csv`, 1900–2030, via
//! [`crate::physics::igrf::IgrfModel::dipole_epochs`]). Writing the
//! degree-1 potential as V = R³ (g·r)/r³ with g = (g₁¹, h₁¹, g₁⁰) in Earth-fixed axes gives
//! B = R³/r³ [3(g·r̂)r̂ − g], i.e. eq. (21) with K = R³|g| and k̂_m = −g/|g|:
//! - tilt β = acos(−g₁⁰/|g|) (angle between k̂_m and the rotation axis, ≈ 10.7° in 1993);
//! - east longitude of the northern geomagnetic pole λ = atan2(−h₁¹, −g₁¹) (≈ −71.3°);
//! - the pole's right ascension advances with the Earth's rotation, α_pole = GMST + λ, so
//!   the node of the geomagnetic equator of eqs. (26)–(29) is η = GMST(t) + λ + 90°.
//!
//! The dipole strength defaults to the epoch's K = R³|g| (R = 6371.2 km, the IGRF
//! reference radius; 7.84×10¹⁵ Wb·m in 1993). [`WERTZ_DIPOLE_STRENGTH_T_M3`] is the value
//! the report used, available through [`TiltedDipole::with_strength_t_m3`].
//!
//! Neglected (all well below the dipole-vs-IGRF model error of ~10–20 %): the offset of the
//! dipole centre, polar motion, the difference between the Earth-fixed pole and the mean
//! pole of date, and the secular change of the coefficients within one simulation.

use crate::physics::chebyshev::ChebyshevTable;
use crate::physics::frames::dcm_orbital_from_equatorial;
use crate::physics::orbit::{KeplerElements, OrbitError, solve_kepler};
use crate::physics::time::{Epoch, SECONDS_PER_DAY, gmst_rad};
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// IGRF reference radius a = 6371.2 km (m) — the radius the Gauss coefficients refer to.
pub use crate::physics::igrf::IGRF_REFERENCE_RADIUS_M;

/// Dipole strength R³·H₀ = 7.943×10¹⁵ Wb·m (= T·m³) used by seed 000 (Wertz 1978,
/// Appendix H, 1975 field); ERRATA 3.
pub const WERTZ_DIPOLE_STRENGTH_T_M3: f64 = 7.943e15;

/// Rate of Greenwich mean sidereal time, 360.98564736629°/day (rad/s): the derivative of
/// the GMST expression of [`crate::physics::time::gmst_rad`] (Meeus eq. 12.4), neglecting
/// its T² term (< 1e-13 relative).
pub const GMST_RATE_RAD_S: f64 =
    360.985_647_366_29 / SECONDS_PER_DAY * (std::f64::consts::PI / 180.0);

/// Errors from the geomagnetic model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GeomagError {
    /// The bundled IGRF table failed to load.
    #[error("IGRF table: {0}")]
    Igrf(#[from] crate::physics::igrf::IgrfError),
    /// The epoch lies outside the table.
    #[error("epoch {decimal_year:.3} outside the IGRF dipole table ({first_year}–{last_year})")]
    EpochOutOfRange {
        /// Requested epoch (decimal year).
        decimal_year: f64,
        /// First epoch of the table (year).
        first_year: f64,
        /// Last epoch of the table (year).
        last_year: f64,
    },
    /// The coefficients describe no dipole (|g| = 0 or non-finite).
    #[error("degenerate dipole coefficients: |g| = {norm_nt} nT")]
    Degenerate {
        /// |g| (nT).
        norm_nt: f64,
    },
    /// The orbit is invalid.
    #[error(transparent)]
    Orbit(#[from] OrbitError),
}

/// IGRF degree-1 Gauss coefficients at one epoch (nT).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IgrfDipoleCoefficients {
    /// Epoch (decimal year).
    pub epoch_year: f64,
    /// g₁⁰ (nT).
    pub g10_nt: f64,
    /// g₁¹ (nT).
    pub g11_nt: f64,
    /// h₁¹ (nT).
    pub h11_nt: f64,
}

/// The bundled dipole table: the degree-1 rows of the bundled IGRF-14 table
/// ([`crate::physics::igrf::IgrfModel::bundled`]), one per epoch.
pub fn bundled_igrf_dipole_table() -> Result<Vec<IgrfDipoleCoefficients>, GeomagError> {
    let model = crate::physics::igrf::IgrfModel::bundled()?;
    Ok(model
        .dipole_epochs()
        .into_iter()
        .map(
            |(epoch_year, g10_nt, g11_nt, h11_nt)| IgrfDipoleCoefficients {
                epoch_year,
                g10_nt,
                g11_nt,
                h11_nt,
            },
        )
        .collect())
}

/// Decimal year of an epoch, as the IGRF's coefficients are interpolated in
/// ([`crate::physics::igrf::decimal_year_from_jd`]: 2000.0 at 2000-01-01 00:00 UTC, years
/// of 365.25 days; the dipole changes by < 0.001 % per day).
pub fn decimal_year(epoch: Epoch) -> f64 {
    crate::physics::igrf::decimal_year_from_jd(epoch.jd_utc())
}

/// The coefficients at `decimal_year`, linearly interpolated between the bracketing
/// epochs of `table` (the IGRF prescription between 5-year models).
pub fn interpolate_dipole(
    table: &[IgrfDipoleCoefficients],
    decimal_year: f64,
) -> Result<IgrfDipoleCoefficients, GeomagError> {
    let out_of_range = || GeomagError::EpochOutOfRange {
        decimal_year,
        first_year: table.first().map_or(f64::NAN, |r| r.epoch_year),
        last_year: table.last().map_or(f64::NAN, |r| r.epoch_year),
    };
    let k = table
        .windows(2)
        .position(|w| w[0].epoch_year <= decimal_year && decimal_year <= w[1].epoch_year)
        .ok_or_else(out_of_range)?;
    let (a, b) = (table[k], table[k + 1]);
    let f = (decimal_year - a.epoch_year) / (b.epoch_year - a.epoch_year);
    let lerp = |x: f64, y: f64| x + f * (y - x);
    Ok(IgrfDipoleCoefficients {
        epoch_year: decimal_year,
        g10_nt: lerp(a.g10_nt, b.g10_nt),
        g11_nt: lerp(a.g11_nt, b.g11_nt),
        h11_nt: lerp(a.h11_nt, b.h11_nt),
    })
}

/// A tilted, Earth-centred, Earth-fixed dipole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltedDipole {
    /// Dipole strength K = R³·H₀ (T·m³ = Wb·m); B = K/r³ at the magnetic equator.
    pub strength_t_m3: f64,
    /// Tilt β (rad): angle between the northern geomagnetic pole k̂_m and the rotation axis
    /// (seed 000 Figure 1, eqs. 26–29).
    pub tilt_rad: f64,
    /// East longitude λ of the northern geomagnetic pole (rad, Earth-fixed).
    pub pole_east_longitude_rad: f64,
}

impl TiltedDipole {
    /// The dipole of the IGRF degree-1 coefficients (ERRATA 4): K = a³|g|,
    /// β = acos(−g₁⁰/|g|), λ = atan2(−h₁¹, −g₁¹), with |g| = √(g₁⁰² + g₁¹² + h₁¹²) and
    /// a = [`IGRF_REFERENCE_RADIUS_M`].
    pub fn from_igrf(c: &IgrfDipoleCoefficients) -> Result<Self, GeomagError> {
        let norm_nt = (c.g10_nt * c.g10_nt + c.g11_nt * c.g11_nt + c.h11_nt * c.h11_nt).sqrt();
        if !(norm_nt.is_finite() && norm_nt > 0.0) {
            return Err(GeomagError::Degenerate { norm_nt });
        }
        Ok(Self {
            strength_t_m3: IGRF_REFERENCE_RADIUS_M.powi(3) * norm_nt * 1e-9,
            tilt_rad: (-c.g10_nt / norm_nt).clamp(-1.0, 1.0).acos(),
            pole_east_longitude_rad: (-c.h11_nt).atan2(-c.g11_nt),
        })
    }

    /// The dipole of the bundled IGRF table at `epoch` (interpolated).
    pub fn bundled_at(epoch: Epoch) -> Result<Self, GeomagError> {
        Self::from_igrf(&interpolate_dipole(
            &bundled_igrf_dipole_table()?,
            decimal_year(epoch),
        )?)
    }

    /// The same orientation with another strength K (T·m³), e.g.
    /// [`WERTZ_DIPOLE_STRENGTH_T_M3`] as in seed 000.
    pub fn with_strength_t_m3(self, strength_t_m3: f64) -> Self {
        Self {
            strength_t_m3,
            ..self
        }
    }

    /// Unit vector k̂_m of the northern geomagnetic pole in the equatorial frame at
    /// Greenwich sidereal angle `gmst_rad`: seed 000 eqs. (29)/(32d–f),
    /// k̂_m = (sin β sin η, −sin β cos η, cos β), with η = GMST + λ + 90° (ERRATA 4).
    pub fn axis_equatorial(&self, gmst_rad: f64) -> Vector3<f64> {
        let eta = gmst_rad + self.pole_east_longitude_rad + std::f64::consts::FRAC_PI_2;
        let (sb, cb) = self.tilt_rad.sin_cos();
        let (se, ce) = eta.sin_cos();
        Vector3::new(sb * se, -sb * ce, cb)
    }

    /// The field B (T, equatorial frame) at the position `r_m` (m, equatorial frame) for the
    /// dipole axis `k_m` (unit, equatorial): seed 000 eq. (21)/(35),
    /// B = K/r³ [k̂_m − 3 (î_s·k̂_m) î_s].
    pub fn field_t(&self, r_m: &Vector3<f64>, k_m: &Vector3<f64>) -> Vector3<f64> {
        let r = r_m.norm();
        let i_s = r_m / r;
        (k_m - i_s * (3.0 * i_s.dot(k_m))) * (self.strength_t_m3 / (r * r * r))
    }
}

/// Unit radius vector î_s of seed 000 eqs. (22)–(25)/(32a–c) in the equatorial frame: the
/// first row of R₁ = R_Z(ω + ν) R_X(I) R_Z(Ω) (the 3-1-3 rotation of
/// [`crate::physics::frames::dcm_orbital_from_equatorial`]).
pub fn radius_unit_vector_eq25(
    raan_rad: f64,
    inclination_rad: f64,
    arg_latitude_rad: f64,
) -> Vector3<f64> {
    dcm_orbital_from_equatorial(raan_rad, inclination_rad, arg_latitude_rad)
        .row(0)
        .transpose()
}

/// The field B in the body frame, seed 000 eqs. (36)–(39): B_body = A · B_eq, with A the
/// attitude matrix of eq. (04) ([`crate::physics::quaternion::AttitudeQuaternion::dcm_body_from_equatorial`]).
pub fn field_body_t(
    dcm_body_from_equatorial: &Matrix3<f64>,
    b_equatorial_t: &Vector3<f64>,
) -> Vector3<f64> {
    dcm_body_from_equatorial * b_equatorial_t
}

/// (sin E, cos E) of the eccentric anomaly E solving Kepler's equation M = E − e sin E.
///
/// Newton's method from E₀ = M, each iterate with its own sin/cos, stopped once the
/// quadratic convergence bound e/(2(1 − e))·d² of the last correction d is below 1e-16
/// rad; that last correction is applied to sin E, cos E by the second-order Taylor update
/// (error d³/6 < 1e-21), saving one sin/cos. For the SCD orbits (e < 0.005) this takes two
/// sin/cos evaluations instead of the four or five of a general solver — it is the inner
/// loop of the attitude integrator. Falls back to [`solve_kepler`] if Newton has not
/// converged after 30 iterations (possible only for e close to 1).
pub fn kepler_sin_cos(mean_anomaly_rad: f64, e: f64) -> (f64, f64) {
    let m = mean_anomaly_rad;
    let mut ecc = m;
    let (mut s, mut c) = ecc.sin_cos();
    let k = e / (2.0 * (1.0 - e));
    for _ in 0..30 {
        let d = -(ecc - e * s - m) / (1.0 - e * c);
        if k * d * d < 1e-16 {
            let h = 0.5 * d * d;
            return (s + c * d - s * h, c - s * d - c * h);
        }
        ecc += d;
        (s, c) = ecc.sin_cos();
    }
    solve_kepler(m, e).sin_cos()
}

/// The dipole field seen along a Keplerian orbit (seed 000 §3.2 with §4's "movimento
/// kepleriano"; no J2 drift — over one or two orbits J2 moves the node by < 0.5°).
///
/// Time `t_s` is seconds after `epoch`, at which the orbit has the mean anomaly of
/// `elements`. Everything that does not depend on t is precomputed, so one evaluation is
/// a Kepler solve, two sin/cos pairs and a few dozen flops (it is the inner loop of the
/// attitude integrator).
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitDipoleField {
    dipole: TiltedDipole,
    gmst0_rad: f64,
    a_m: f64,
    e: f64,
    b_m: f64,
    mean_motion_rad_s: f64,
    mean_anomaly0_rad: f64,
    p_hat: Vector3<f64>,
    q_hat: Vector3<f64>,
    sin_tilt: f64,
    cos_tilt: f64,
    eta0_rad: f64,
}

impl OrbitDipoleField {
    /// The field along `elements` (at `epoch`) for `dipole`, with the pole's right ascension
    /// following GMST from `epoch` ([`crate::physics::time::gmst_rad`], then
    /// [`GMST_RATE_RAD_S`]).
    pub fn new(
        dipole: TiltedDipole,
        elements: &KeplerElements,
        epoch: Epoch,
    ) -> Result<Self, GeomagError> {
        elements.validate()?;
        let m = elements.dcm_equatorial_from_perifocal();
        let gmst0_rad = gmst_rad(epoch);
        let (sin_tilt, cos_tilt) = dipole.tilt_rad.sin_cos();
        Ok(Self {
            dipole,
            gmst0_rad,
            a_m: elements.a_m,
            e: elements.e,
            b_m: elements.a_m * (1.0 - elements.e * elements.e).sqrt(),
            mean_motion_rad_s: elements.mean_motion_rad_s(),
            mean_anomaly0_rad: elements.mean_anomaly_rad,
            p_hat: m.column(0).into_owned(),
            q_hat: m.column(1).into_owned(),
            sin_tilt,
            cos_tilt,
            eta0_rad: gmst0_rad + dipole.pole_east_longitude_rad + std::f64::consts::FRAC_PI_2,
        })
    }

    /// The dipole.
    pub fn dipole(&self) -> &TiltedDipole {
        &self.dipole
    }

    /// GMST at the epoch (rad).
    pub fn gmst0_rad(&self) -> f64 {
        self.gmst0_rad
    }

    /// Satellite position (m, equatorial) at `t_s`: r = a(cos E − e) P̂ + a√(1−e²) sin E Q̂,
    /// E from Kepler's equation at M = M₀ + n t (Vallado 4th ed. eqs. 2-62, 2-9).
    pub fn position_m(&self, t_s: f64) -> Vector3<f64> {
        let (se, ce) = kepler_sin_cos(
            self.mean_anomaly0_rad + self.mean_motion_rad_s * t_s,
            self.e,
        );
        self.p_hat * (self.a_m * (ce - self.e)) + self.q_hat * (self.b_m * se)
    }

    /// Northern geomagnetic pole k̂_m (unit, equatorial) at `t_s` (eq. 29, η advancing with
    /// GMST).
    pub fn dipole_axis(&self, t_s: f64) -> Vector3<f64> {
        let (se, ce) = (self.eta0_rad + GMST_RATE_RAD_S * t_s).sin_cos();
        Vector3::new(self.sin_tilt * se, -self.sin_tilt * ce, self.cos_tilt)
    }

    /// The field B (T, equatorial frame) at the satellite at `t_s` — seed 000 eq. (35).
    pub fn field_equatorial_t(&self, t_s: f64) -> Vector3<f64> {
        self.dipole
            .field_t(&self.position_m(t_s), &self.dipole_axis(t_s))
    }

    /// This field tabulated as piecewise Chebyshev series over [0, `t_end_s`]
    /// ([`TabulatedOrbitField`]).
    pub fn tabulated(&self, t_end_s: f64) -> TabulatedOrbitField {
        TabulatedOrbitField::new(self.clone(), t_end_s)
    }
}

/// A geomagnetic field in the equatorial frame as a function of time.
pub trait EquatorialField {
    /// B (T, equatorial frame) at `t_s` seconds after the start.
    fn field_equatorial_t(&self, t_s: f64) -> Vector3<f64>;
}

impl EquatorialField for OrbitDipoleField {
    fn field_equatorial_t(&self, t_s: f64) -> Vector3<f64> {
        OrbitDipoleField::field_equatorial_t(self, t_s)
    }
}

/// Segment length of [`TabulatedOrbitField`] (s).
pub const TABLE_SEGMENT_S: f64 = 20.0;
/// Number of coefficients (degree + 1) per segment and component of [`TabulatedOrbitField`].
pub const TABLE_DEGREE_PLUS_ONE: usize = 8;

/// [`OrbitDipoleField`] represented by polynomials of degree 7 on 20-s segments.
///
/// The field along the orbit depends on time only (not on the attitude), and varies on the
/// orbital and sidereal time scales (its fastest harmonic, ~3n ≈ 3×10⁻³ rad/s, turns by
/// 0.03 rad in half a segment), so the degree-7 polynomial interpolating it at the 8
/// Chebyshev points of each segment reproduces it to ~1e-16 relative (the bound
/// (0.03)⁸/8! ≈ 2e-17; measured < 1e-13 in the tests, i.e. at rounding level). The
/// integrator evaluates the field about 2×10⁶ times per orbit; the polynomial (Horner, 7
/// multiply-adds per component) replaces three sin/cos pairs and a Kepler solve. Outside
/// [0, t_end] the exact model is used.
#[derive(Debug, Clone, PartialEq)]
pub struct TabulatedOrbitField {
    exact: OrbitDipoleField,
    table: ChebyshevTable<3, TABLE_DEGREE_PLUS_ONE>,
}

impl TabulatedOrbitField {
    /// Tabulates `exact` over [0, `t_end_s`] ([`ChebyshevTable`]).
    pub fn new(exact: OrbitDipoleField, t_end_s: f64) -> Self {
        let table = ChebyshevTable::new(
            |t| {
                let b = exact.field_equatorial_t(t);
                [b[0], b[1], b[2]]
            },
            TABLE_SEGMENT_S,
            t_end_s,
        );
        Self { exact, table }
    }

    /// The exact model behind the table.
    pub fn exact(&self) -> &OrbitDipoleField {
        &self.exact
    }
}

impl EquatorialField for TabulatedOrbitField {
    fn field_equatorial_t(&self, t_s: f64) -> Vector3<f64> {
        if !self.table.covers(t_s) {
            return self.exact.field_equatorial_t(t_s);
        }
        Vector3::from(self.table.at(t_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::orbit::true_from_mean;

    fn scd1_elements() -> KeplerElements {
        KeplerElements {
            mean_anomaly_rad: 0.3,
            ..crate::physics::orbit::scd1_table01_elements()
        }
    }

    #[test]
    fn tabulated_field_reproduces_the_exact_model() {
        let epoch = Epoch::from_gregorian_utc(2002, 3, 12, 0, 0, 0.0);
        let el = KeplerElements {
            e: 0.00178,
            ..scd1_elements()
        };
        let exact =
            OrbitDipoleField::new(TiltedDipole::bundled_at(epoch).unwrap(), &el, epoch).unwrap();
        let table = exact.tabulated(6000.0);
        let mut worst: f64 = 0.0;
        for k in 0..=12_000 {
            let t = f64::from(k) * 0.5 + 1e-3 * f64::from(k % 7);
            let b = exact.field_equatorial_t(t);
            let bt = EquatorialField::field_equatorial_t(&table, t.min(6000.0));
            let b = if t > 6000.0 {
                exact.field_equatorial_t(6000.0)
            } else {
                b
            };
            worst = worst.max((bt - b).norm() / b.norm());
        }
        assert!(worst < 1e-13, "worst relative error {worst:e}");
        // Outside the table: the exact model.
        assert_eq!(
            EquatorialField::field_equatorial_t(&table, 7000.0),
            exact.field_equatorial_t(7000.0)
        );
    }

    #[test]
    fn fast_kepler_matches_the_general_solver() {
        for &e in &[0.0, 0.00178, 0.00453, 0.05, 0.3, 0.7, 0.95] {
            for k in -40..40 {
                let m = f64::from(k) * 0.31 + 0.05;
                let (s, c) = kepler_sin_cos(m, e);
                let (s_ref, c_ref) = solve_kepler(m, e).sin_cos();
                assert!(
                    (s - s_ref).abs() < 2e-15 && (c - c_ref).abs() < 2e-15,
                    "e={e} M={m}: {:e} {:e}",
                    s - s_ref,
                    c - c_ref
                );
            }
        }
    }

    #[test]
    fn bundled_table_parses_and_interpolates() {
        let t = bundled_igrf_dipole_table().unwrap();
        assert_eq!(t.first().unwrap().epoch_year, 1900.0);
        assert_eq!(t.last().unwrap().epoch_year, 2030.0);
        // IGRF-14 1990.0 and 1995.0 rows exactly; the midpoint is their mean.
        let c = interpolate_dipole(&t, 1992.5).unwrap();
        assert!((c.g10_nt - (-29775.0 - 29692.0) / 2.0).abs() < 1e-9);
        assert!((c.h11_nt - (5406.0 + 5306.0) / 2.0).abs() < 1e-9);
        let at_node = interpolate_dipole(&t, 2000.0).unwrap();
        assert_eq!(at_node.g11_nt, -1728.2);
        assert!(matches!(
            interpolate_dipole(&t, 1899.0),
            Err(GeomagError::EpochOutOfRange { .. })
        ));
    }

    #[test]
    fn errata4_dipole_orientation_of_the_seed_epochs() {
        // ERRATA 4: β ≈ 10.7°, pole at east longitude ≈ −71.3° for 1993.7;
        // β ≈ 10.4°, ≈ −71.7° for 2002.2. "≈" is read as ±0.1°.
        let scd1 =
            TiltedDipole::bundled_at(Epoch::from_gregorian_utc(1993, 8, 31, 0, 0, 0.0)).unwrap();
        assert!(
            (scd1.tilt_rad.to_degrees() - 10.7).abs() < 0.1,
            "{}",
            scd1.tilt_rad.to_degrees()
        );
        assert!(
            (scd1.pole_east_longitude_rad.to_degrees() + 71.3).abs() < 0.1,
            "{}",
            scd1.pole_east_longitude_rad.to_degrees()
        );
        let scd2 =
            TiltedDipole::bundled_at(Epoch::from_gregorian_utc(2002, 3, 12, 0, 0, 0.0)).unwrap();
        assert!(
            (scd2.tilt_rad.to_degrees() - 10.4).abs() < 0.1,
            "{}",
            scd2.tilt_rad.to_degrees()
        );
        assert!(
            (scd2.pole_east_longitude_rad.to_degrees() + 71.7).abs() < 0.1,
            "{}",
            scd2.pole_east_longitude_rad.to_degrees()
        );
        // Strength: R³|g| ≈ 7.84e15 T·m³ in 1993, ~1.3 % below Wertz's 1975 value (ERRATA 3).
        assert!(
            (scd1.strength_t_m3 / WERTZ_DIPOLE_STRENGTH_T_M3 - 0.987).abs() < 0.005,
            "{}",
            scd1.strength_t_m3
        );
    }

    #[test]
    fn eq21_matches_igrf_degree1_synthesis() {
        // Independent check: the IGRF spherical-harmonic field of degree 1 in geocentric
        // spherical components, B_r = 2(a/r)³[g10 cosθ + (g11 cosφ + h11 sinφ) sinθ],
        // B_θ = (a/r)³[g10 sinθ − (g11 cosφ + h11 sinφ) cosθ], B_φ = (a/r)³[g11 sinφ − h11 cosφ]
        // (e.g. Langel 1987, eq. 4.8 ff.). At GMST = 0 the equatorial and Earth-fixed axes
        // coincide.
        let c = IgrfDipoleCoefficients {
            epoch_year: 1993.66,
            g10_nt: -29726.0,
            g11_nt: -1810.0,
            h11_nt: 5346.0,
        };
        let dip = TiltedDipole::from_igrf(&c).unwrap();
        let k_m = dip.axis_equatorial(0.0);
        for &(theta_deg, phi_deg, r_m) in &[
            (30.0, 10.0, 7.1e6),
            (95.0, -120.0, 6.9e6),
            (150.0, 200.0, 7.5e6),
            (1.0, 45.0, 6.5e6),
        ] {
            let (st, ct) = f64::to_radians(theta_deg).sin_cos();
            let (sp, cp) = f64::to_radians(phi_deg).sin_cos();
            let f = (IGRF_REFERENCE_RADIUS_M / r_m).powi(3) * 1e-9;
            let br = 2.0 * f * (c.g10_nt * ct + (c.g11_nt * cp + c.h11_nt * sp) * st);
            let bt = f * (c.g10_nt * st - (c.g11_nt * cp + c.h11_nt * sp) * ct);
            let bp = f * (c.g11_nt * sp - c.h11_nt * cp);
            let r_hat = Vector3::new(st * cp, st * sp, ct);
            let t_hat = Vector3::new(ct * cp, ct * sp, -st);
            let p_hat = Vector3::new(-sp, cp, 0.0);
            let expected = r_hat * br + t_hat * bt + p_hat * bp;
            let b = dip.field_t(&(r_hat * r_m), &k_m);
            assert!(
                (b - expected).norm() < 1e-12 * expected.norm(),
                "{b:?} vs {expected:?}"
            );
        }
        // Field points down (into the Earth) in the north: B·r̂ < 0 near the geographic pole.
        assert!(dip.field_t(&Vector3::new(0.0, 0.0, 7e6), &k_m).z < 0.0);
    }

    #[test]
    fn eq21_is_minus_gradient_of_the_dipole_potential() {
        // V = −K (k̂_m·r)/r³ (eq. 12 with ℓ/(4πμ0) → K, ERRATA 3); B = −∇V (eq. 11),
        // checked by central differences.
        let dip = TiltedDipole {
            strength_t_m3: 7.9e15,
            tilt_rad: 0.19,
            pole_east_longitude_rad: -1.24,
        };
        let k = dip.axis_equatorial(1.3);
        let v = |r: &Vector3<f64>| -dip.strength_t_m3 * k.dot(r) / r.norm().powi(3);
        let r0 = Vector3::new(3.1e6, -5.2e6, 3.3e6);
        let h = 10.0;
        let grad = Vector3::from_fn(|i, _| {
            let mut e = Vector3::zeros();
            e[i] = h;
            (v(&(r0 + e)) - v(&(r0 - e))) / (2.0 * h)
        });
        let b = dip.field_t(&r0, &k);
        assert!(
            (b + grad).norm() < 1e-8 * b.norm(),
            "{:e}",
            (b + grad).norm() / b.norm()
        );
        // Magnitude at the magnetic equator is K/r³, at the pole 2K/r³.
        let mut eq_dir = k.cross(&Vector3::x());
        eq_dir.normalize_mut();
        let r = 7.0e6;
        assert!(
            (dip.field_t(&(eq_dir * r), &k).norm() - dip.strength_t_m3 / r.powi(3)).abs() < 1e-18
        );
        assert!(
            (dip.field_t(&(k * r), &k).norm() - 2.0 * dip.strength_t_m3 / r.powi(3)).abs() < 1e-18
        );
    }

    #[test]
    fn orbit_field_matches_the_seed_equations_step_by_step() {
        // The fast path (perifocal vectors, Kepler, η from GMST rate) against the report's
        // own route: ν from M, î_s from eqs. (25)/(32a–c), k̂_m from eq. (29) with
        // η = GMST(t) + λ + 90°, then eq. (35).
        let epoch = Epoch::from_gregorian_utc(1993, 8, 31, 6, 0, 0.0);
        let el = scd1_elements();
        let dip = TiltedDipole::bundled_at(epoch).unwrap();
        let model = OrbitDipoleField::new(dip, &el, epoch).unwrap();
        for &t in &[0.0, 777.0, 3001.5, 6000.0] {
            let m = el.mean_anomaly_rad + el.mean_motion_rad_s() * t;
            let nu = true_from_mean(m, el.e);
            let i_s = radius_unit_vector_eq25(el.raan_rad, el.i_rad, el.argp_rad + nu);
            let r = crate::physics::orbit::radius_m(el.a_m, el.e, nu);
            let k_m = dip.axis_equatorial(gmst_rad(epoch.plus_seconds(t)));
            let expected = dip.field_t(&(i_s * r), &k_m);
            let b = model.field_equatorial_t(t);
            assert!(
                (b - expected).norm() < 1e-9 * expected.norm(),
                "t={t}: {:e}",
                (b - expected).norm() / expected.norm()
            );
            // Typical magnitude at ~760 km altitude: 2–5e-5 T.
            assert!((1.5e-5..6e-5).contains(&b.norm()), "{}", b.norm());
        }
    }

    #[test]
    fn body_field_is_the_attitude_matrix_times_the_equatorial_field() {
        // Eq. (39): B_x = B_X qA + B_Y qD + B_Z qG etc. with qA..qI of eq. (37).
        let q =
            crate::physics::quaternion::AttitudeQuaternion::new(0.2269, 0.01654, 0.0708, 0.9712)
                .normalized()
                .unwrap();
        let (q1, q2, q3, q4) = (q.q1, q.q2, q.q3, q.q4);
        let qa = q1 * q1 - q2 * q2 - q3 * q3 + q4 * q4;
        let qb = 2.0 * (q1 * q2 - q3 * q4);
        let qc = 2.0 * (q1 * q3 + q2 * q4);
        let qd = 2.0 * (q1 * q2 + q3 * q4);
        let qe = -q1 * q1 + q2 * q2 - q3 * q3 + q4 * q4;
        let qf = 2.0 * (q2 * q3 - q1 * q4);
        let qg = 2.0 * (q1 * q3 - q2 * q4);
        let qh = 2.0 * (q2 * q3 + q1 * q4);
        let qi = -q1 * q1 - q2 * q2 + q3 * q3 + q4 * q4;
        let be = Vector3::new(1.2e-5, -2.3e-5, 3.1e-5);
        let expected = Vector3::new(
            be.x * qa + be.y * qd + be.z * qg,
            be.x * qb + be.y * qe + be.z * qh,
            be.x * qc + be.y * qf + be.z * qi,
        );
        let b = field_body_t(&q.dcm_body_from_equatorial(), &be);
        assert!((b - expected).norm() < 1e-15 * be.norm());
    }
}
