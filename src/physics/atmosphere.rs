//! TD88 thermospheric density model (Sehnal & Pospíšilová 1988), in its corrected form.
//!
//! Source: L. Sehnal, L. Pospíšilová, "Thermospheric model TD88", preprint no. 67,
//! Astronomical Institute of the Czechoslovak Academy of Sciences, Ondřejov (1988); the
//! constants are seed 001 Appendix A (Tables A1–A3), the formula seed 001 eqs. (44)–(46)
//! **as corrected by ERRATA item 15**:
//!
//! ```text
//! ρ = f_x · f_0 · k_0 · Σ_{n=1..7} g_n · [K_n0 + Σ_{j=1..3} K_nj · exp((120 − h)/(29 j))]
//!
//! f_x = 1 + a1 (F_x − F_b)       F_x: daily F10.7,  F_b: 81-day mean F10.7 (sfu)
//! f_0 = a2 + f_m,   f_m = (F_b − 60)/160
//! k_0 = 1 + a3 (K_p − 3)
//! g1 = 1
//! g2 = f_m + a4                                              (see "g2" below)
//! g3 = sin(2π (d − p3)/365) · sin φ                          annual, latitudinal
//! g4 = (a5 f_m + 1) · sin(2π (d − p4)/365)                   annual
//! g5 = (a6 f_m + 1) · sin(4π (d − p5)/365)                   semi-annual
//! g6 = (a7 f_m + 1) · sin(2π (t − p6)/24) · cos φ            diurnal
//! g7 = (a8 f_m + 1) · sin(4π (t − p7)/24) · cos² φ           semi-diurnal
//! ```
//! h altitude (km), d day of the year, t local solar time (h), φ latitude. ρ in kg/m³.
//!
//! What the report prints, and why it is not used (ERRATA 15):
//! - the inner sum of eq. (44) starts at j = 0, which divides by zero (29·0); it runs
//!   j = 1..3, K_n0 being the constant term;
//! - eq. (46) lacks the annual g4 (its "g4" is the semi-annual g5) and writes the
//!   periodic arguments without their 2π/365 and 2π/24 factors;
//! - local solar time is t = 12 h + (α_sat − α_sun)/15° ([`local_solar_time_rad`]).
//!
//! **g2.** The report prints g2 = f_m/(2 + a4); we use **g2 = f_m + a4** by default.
//! Reasons: (1) published TD88 implementations use f_m + a4 (e.g. the Micro-X
//! launch-window code's `Density.m`, which has the same a_i and p_n); (2) it matches the
//! model's pattern "constant + f_m" (f_0 = a2 + f_m), a4 = 0.0471 being an additive
//! constant like a2, whereas dividing by (2 + a4) would make a4 a 2 % correction nobody
//! would fit; (3) it gives the larger solar-cycle contrast, nearer NRLMSISE-00's: the
//! daily-mean ratio ρ(F = 200)/ρ(F = 70) at 750 km is 19.6 in NRLMSISE-00, 9.6 with
//! f_m + a4 and 7.3 with the printed form (400 km: 8.6 / 7.7 / 6.0). The price, stated
//! openly: with Appendix A's constants the f_m + a4 form sits ×1.25–2.2 above
//! NRLMSISE-00 at 400–750 km for F10.7 = 150–200, the printed form ×0.86–1.45. Both forms
//! are selectable ([`G2Form`]); the unit tests pin both against NRLMSISE-00.
//!
//! Validity: 150–750 km (the model's fit range). Outside it [`td88_density_kg_m3`]
//! returns [`AtmosphereError::AltitudeOutOfRange`]; [`td88_density_extrapolated`]
//! evaluates the same formula above 750 km up to a caller-chosen ceiling and flags the
//! result. The SCD1/SCD2 orbits (729–795 km) need the flagged extrapolation.
//!
//! Units: the public API is SI (altitude in m, latitude and local solar time as angles in
//! rad); the TD88 internals work in km, days and hours as the model was fitted.

use crate::physics::orbit::R_EARTH_M;
use crate::physics::sun::sun_position;
use crate::physics::time::Epoch;
use nalgebra::Vector3;
use std::f64::consts::{PI, TAU};
use thiserror::Error;

/// Lower end of TD88's validity range (m).
pub const TD88_MIN_ALT_M: f64 = 150_000.0;
/// Upper end of TD88's validity range (m).
pub const TD88_MAX_ALT_M: f64 = 750_000.0;
/// Highest altitude (m) up to which [`td88_density_extrapolated`] accepts a request.
/// Above ~1000 km the thermosphere gives way to the exosphere (helium, hydrogen) and the
/// three TD88 exponentials have no meaning at all.
pub const TD88_EXTRAPOLATION_CEILING_M: f64 = 1_000_000.0;

/// K_nj (kg/m³), n = 1..7 (rows), j = 0..3 (columns) — seed 001 Appendix A, Table A1.
pub const TD88_K: [[f64; 4]; 7] = [
    [2.96815e-15, 7.66373e-9, 1.65738e-10, 3.87086e-11],
    [2.81456e-14, -4.40149e-9, 3.34283e-10, 9.35229e-11],
    [-1.233e-14, 1.18107e-10, -1.47817e-10, 1.51755e-12],
    [-1.14892e-17, -1.59664e-11, 6.46708e-12, 2.04955e-12],
    [-3.90065e-16, -2.40755e-10, -1.39856e-11, -3.05949e-12],
    [7.42439e-15, 6.43785e-11, 1.36185e-10, 3.517e-11],
    [-3.41594e-16, 7.44666e-12, 4.5416e-12, 2.07975e-12],
];
/// a_i, i = 1..8 (dimensionless; a1 per sfu) — seed 001 Appendix A, Table A2.
pub const TD88_A: [f64; 8] = [0.007, 0.2875, 0.04762, 0.0471, 7.0, 7.0, 0.3333, 15.0];
/// Phases p3, p4, p5 (days of the year) — seed 001 Appendix A, Table A3.
pub const TD88_P_DAYS: [f64; 3] = [263.0, -263.0, -29.41];
/// Phases p6, p7 (hours of local solar time) — seed 001 Appendix A, Table A3.
pub const TD88_P_HOURS: [f64; 2] = [8.0913, 10.0813];
/// Scale-height unit of the exponentials (km): exp((120 − h)/(29 j)) — seed 001 eq. (44)
/// (inner sum j = 1..3, ERRATA 15).
pub const TD88_SCALE_KM: f64 = 29.0;
/// Reference altitude of the exponentials (km) — seed 001 eq. (44).
pub const TD88_REF_ALT_KM: f64 = 120.0;

/// Errors of the atmosphere models.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AtmosphereError {
    /// The altitude is outside the range the model (or the requested extrapolation) covers.
    #[error("altitude {alt_m} m outside the TD88 range [{min_m}, {max_m}] m")]
    AltitudeOutOfRange {
        /// Requested altitude (m).
        alt_m: f64,
        /// Lowest accepted altitude (m).
        min_m: f64,
        /// Highest accepted altitude (m).
        max_m: f64,
    },
    /// An input is not finite or outside its physical range.
    #[error("invalid TD88 input {name} = {value}: {reason}")]
    InvalidInput {
        /// Input name (with its unit suffix).
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
}

/// Solar and geomagnetic activity for TD88.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpaceWeather {
    /// Daily 10.7 cm solar radio flux F_x (solar flux units, 10⁻²² W m⁻² Hz⁻¹).
    pub f107_sfu: f64,
    /// 81-day (three solar rotations) mean 10.7 cm flux F_b (sfu).
    pub f107_81day_sfu: f64,
    /// Planetary geomagnetic index K_p (0–9).
    pub kp: f64,
}

/// Which g2 expression to use (see the module docs, "g2").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum G2Form {
    /// g2 = f_m + a4 — published TD88 implementations; the default.
    #[default]
    FmPlusA4,
    /// g2 = f_m/(2 + a4) — as printed in seed 001 eq. (46).
    AsPrintedFmOver2PlusA4,
}

/// Where and when the density is wanted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Td88Input {
    /// Altitude above the Earth's equatorial radius, h = r − R_T (m) — seed 001 eq. (44).
    pub altitude_m: f64,
    /// Latitude φ (rad), e.g. from seed 001 eq. (47) φ = asin(sin(ω + ν) sin I).
    pub latitude_rad: f64,
    /// Local solar time as an angle (rad, 0 = midnight, π = noon); see
    /// [`local_solar_time_rad`].
    pub local_solar_time_rad: f64,
    /// Day of the year d (1 = 1 January, fraction allowed).
    pub day_of_year: f64,
    /// Solar and geomagnetic activity.
    pub weather: SpaceWeather,
}

/// A density with a flag telling whether it came from outside the model's fit range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DensityEstimate {
    /// Mass density ρ (kg/m³).
    pub rho_kg_m3: f64,
    /// True when the altitude was above [`TD88_MAX_ALT_M`] (extrapolated).
    pub extrapolated: bool,
}

/// Local solar time as an angle (rad, in [0, 2π), 0 = local midnight):
/// t = 12 h + (α_sat − α_sun)/15° (ERRATA 15), i.e. π + (α_sat − α_sun).
pub fn local_solar_time_rad(alpha_sat_rad: f64, alpha_sun_rad: f64) -> f64 {
    (PI + alpha_sat_rad - alpha_sun_rad).rem_euclid(TAU)
}

/// TD88 density (kg/m³) inside the model's validity range 150–750 km, with the default
/// g2 = f_m + a4. Outside the range: [`AtmosphereError::AltitudeOutOfRange`].
pub fn td88_density_kg_m3(input: &Td88Input) -> Result<f64, AtmosphereError> {
    td88_density_with_g2_kg_m3(input, G2Form::default())
}

/// As [`td88_density_kg_m3`] with an explicit choice of the g2 expression.
pub fn td88_density_with_g2_kg_m3(input: &Td88Input, g2: G2Form) -> Result<f64, AtmosphereError> {
    check_altitude(input.altitude_m, TD88_MAX_ALT_M)?;
    check_inputs(input)?;
    Ok(td88_formula(input, g2))
}

/// TD88 density evaluated also above 750 km, up to `max_alt_m` (at most
/// [`TD88_EXTRAPOLATION_CEILING_M`]), the result flagged `extrapolated` when above the fit
/// range. The same formula is used (its three exponentials continue smoothly); no
/// exospheric physics is added. Below 150 km it is an error, as is an altitude above
/// `max_alt_m`.
pub fn td88_density_extrapolated(
    input: &Td88Input,
    max_alt_m: f64,
) -> Result<DensityEstimate, AtmosphereError> {
    let ceiling = max_alt_m.min(TD88_EXTRAPOLATION_CEILING_M);
    check_altitude(input.altitude_m, ceiling)?;
    check_inputs(input)?;
    Ok(DensityEstimate {
        rho_kg_m3: td88_formula(input, G2Form::default()),
        extrapolated: input.altitude_m > TD88_MAX_ALT_M,
    })
}

/// Day of the year of an epoch (1.0 = 1 January 0 h UTC, with the fraction of the day).
///
/// Calendar year from the Julian date by Meeus, *Astronomical Algorithms* 2nd ed.,
/// ch. 7 (Gregorian dates).
pub fn day_of_year(epoch: Epoch) -> f64 {
    let jd = epoch.jd_utc() + 0.5;
    let z = jd.floor();
    let alpha = ((z - 1_867_216.25) / 36_524.25).floor();
    let a = z + 1.0 + alpha - (alpha / 4.0).floor();
    let b = a + 1524.0;
    let c = ((b - 122.1) / 365.25).floor();
    let d = (365.25 * c).floor();
    let e = ((b - d) / 30.6001).floor();
    let month = if e < 14.0 { e - 1.0 } else { e - 13.0 };
    let year = if month > 2.0 { c - 4716.0 } else { c - 4715.0 };
    // `year` is an integer-valued float well inside i32.
    let year_start = Epoch::from_gregorian_utc(year as i32, 1, 1, 0, 0, 0.0);
    epoch.day_of_year(year_start)
}

/// TD88 inputs at a satellite position `r_eq_m` (m, equatorial frame of date) at `epoch`:
/// altitude h = |r| − R_T, geocentric latitude φ = asin(z/|r|) (seed 001 eq. 47 gives the
/// same for a Keplerian orbit), local solar time from α_sat = atan2(y, x) and the Sun of
/// [`crate::physics::sun`] (ERRATA 15), day of the year from the epoch.
pub fn td88_input_at_position(
    r_eq_m: &Vector3<f64>,
    epoch: Epoch,
    weather: SpaceWeather,
) -> Td88Input {
    td88_input_with_sun(
        r_eq_m,
        sun_position(epoch).ra_rad,
        day_of_year(epoch),
        weather,
    )
}

/// As [`td88_input_at_position`] with the Sun's right ascension `alpha_sun_rad` and the
/// day of the year given (for loops over one orbit, where both change by < 0.1°).
pub fn td88_input_with_sun(
    r_eq_m: &Vector3<f64>,
    alpha_sun_rad: f64,
    day_of_year: f64,
    weather: SpaceWeather,
) -> Td88Input {
    let r = r_eq_m.norm();
    let alpha_sat = r_eq_m.y.atan2(r_eq_m.x);
    Td88Input {
        altitude_m: r - R_EARTH_M,
        latitude_rad: (r_eq_m.z / r).clamp(-1.0, 1.0).asin(),
        local_solar_time_rad: local_solar_time_rad(alpha_sat, alpha_sun_rad),
        day_of_year,
        weather,
    }
}

fn check_altitude(alt_m: f64, max_m: f64) -> Result<(), AtmosphereError> {
    if !(TD88_MIN_ALT_M..=max_m).contains(&alt_m) {
        return Err(AtmosphereError::AltitudeOutOfRange {
            alt_m,
            min_m: TD88_MIN_ALT_M,
            max_m,
        });
    }
    Ok(())
}

fn check_weather(w: &SpaceWeather) -> Result<(), AtmosphereError> {
    let bad = |name, value, reason| {
        Err(AtmosphereError::InvalidInput {
            name,
            value,
            reason,
        })
    };
    if !(w.f107_sfu.is_finite() && w.f107_sfu > 0.0) {
        return bad("f107_sfu", w.f107_sfu, "must be a positive flux");
    }
    if !(w.f107_81day_sfu.is_finite() && w.f107_81day_sfu > 0.0) {
        return bad(
            "f107_81day_sfu",
            w.f107_81day_sfu,
            "must be a positive flux",
        );
    }
    if !(0.0..=9.0).contains(&w.kp) {
        return bad("kp", w.kp, "must be in [0, 9]");
    }
    Ok(())
}

fn check_inputs(input: &Td88Input) -> Result<(), AtmosphereError> {
    check_weather(&input.weather)?;
    let bad = |name, value, reason| {
        Err(AtmosphereError::InvalidInput {
            name,
            value,
            reason,
        })
    };
    if !(-PI / 2.0..=PI / 2.0).contains(&input.latitude_rad) {
        return bad("latitude_rad", input.latitude_rad, "must be in [-π/2, π/2]");
    }
    if !input.local_solar_time_rad.is_finite() {
        return bad(
            "local_solar_time_rad",
            input.local_solar_time_rad,
            "must be finite",
        );
    }
    if !input.day_of_year.is_finite() {
        return bad("day_of_year", input.day_of_year, "must be finite");
    }
    Ok(())
}

/// TD88 with the terms that are constant over an orbit folded in: solar and geomagnetic
/// activity (f_x f_0 k_0, g2 and the f_m amplitudes) and the day of the year (the annual
/// and semi-annual g3, g4, g5). Evaluating it then costs one exponential and two sines
/// per point — for orbit averages (see the module docs for the formula).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Td88Day {
    scale: f64,
    g2: f64,
    annual_lat: f64,
    g4: f64,
    g5: f64,
    amp6: f64,
    amp7: f64,
}

impl Td88Day {
    /// Folds `weather` and `day_of_year` (1 = 1 January) into the model, with the g2 form.
    pub fn new(
        weather: &SpaceWeather,
        day_of_year: f64,
        g2_form: G2Form,
    ) -> Result<Self, AtmosphereError> {
        check_weather(weather)?;
        if !day_of_year.is_finite() {
            return Err(AtmosphereError::InvalidInput {
                name: "day_of_year",
                value: day_of_year,
                reason: "must be finite",
            });
        }
        Ok(Self::new_unchecked(weather, day_of_year, g2_form))
    }

    fn new_unchecked(w: &SpaceWeather, d: f64, g2_form: G2Form) -> Self {
        let a = &TD88_A;
        let fm = (w.f107_81day_sfu - 60.0) / 160.0;
        let fx = 1.0 + a[0] * (w.f107_sfu - w.f107_81day_sfu);
        let f0 = a[1] + fm;
        let k0 = 1.0 + a[2] * (w.kp - 3.0);
        let g2 = match g2_form {
            G2Form::FmPlusA4 => fm + a[3],
            G2Form::AsPrintedFmOver2PlusA4 => fm / (2.0 + a[3]),
        };
        Self {
            scale: fx * f0 * k0,
            g2,
            annual_lat: (TAU * (d - TD88_P_DAYS[0]) / 365.0).sin(),
            g4: (a[4] * fm + 1.0) * (TAU * (d - TD88_P_DAYS[1]) / 365.0).sin(),
            g5: (a[5] * fm + 1.0) * (2.0 * TAU * (d - TD88_P_DAYS[2]) / 365.0).sin(),
            amp6: a[6] * fm + 1.0,
            amp7: a[7] * fm + 1.0,
        }
    }

    /// The formula at altitude `h_km`, latitude given by its sine and cosine, local solar
    /// time `t_h` (hours). No range checks.
    fn eval(&self, h_km: f64, sin_lat: f64, cos_lat: f64, t_h: f64) -> f64 {
        let g = [
            1.0,
            self.g2,
            self.annual_lat * sin_lat,
            self.g4,
            self.g5,
            self.amp6 * (TAU * (t_h - TD88_P_HOURS[0]) / 24.0).sin() * cos_lat,
            self.amp7 * (2.0 * TAU * (t_h - TD88_P_HOURS[1]) / 24.0).sin() * cos_lat * cos_lat,
        ];
        // exp(x/29), exp(x/58), exp(x/87) from one exponential: u = exp(x/174).
        let u = ((TD88_REF_ALT_KM - h_km) / (6.0 * TD88_SCALE_KM)).exp();
        let e3 = u * u;
        let e2 = e3 * u;
        let e1 = e2 * e2;
        let sum: f64 = TD88_K
            .iter()
            .zip(g.iter())
            .map(|(k, gn)| gn * (k[0] + k[1] * e1 + k[2] * e2 + k[3] * e3))
            .sum();
        self.scale * sum
    }

    /// Density (kg/m³) at a satellite position `r_eq_m` (m, equatorial frame of date)
    /// with the Sun at right ascension `alpha_sun_rad`; altitude |r| − R_T, geocentric
    /// latitude, local solar time 12 h + (α_sat − α_sun)/15° (ERRATA 15). Above 750 km the
    /// result is extrapolated (flagged) up to `max_alt_m` (≤ 1000 km); outside, an error.
    pub fn density_at_position(
        &self,
        r_eq_m: &Vector3<f64>,
        alpha_sun_rad: f64,
        max_alt_m: f64,
    ) -> Result<DensityEstimate, AtmosphereError> {
        let r = r_eq_m.norm();
        let alt_m = r - R_EARTH_M;
        check_altitude(alt_m, max_alt_m.min(TD88_EXTRAPOLATION_CEILING_M))?;
        let rho_xy = r_eq_m.x.hypot(r_eq_m.y);
        let t_h = local_solar_time_rad(r_eq_m.y.atan2(r_eq_m.x), alpha_sun_rad) * 24.0 / TAU;
        Ok(DensityEstimate {
            rho_kg_m3: self.eval(alt_m / 1000.0, r_eq_m.z / r, rho_xy / r, t_h),
            extrapolated: alt_m > TD88_MAX_ALT_M,
        })
    }
}

/// The TD88 formula itself (no range checks).
fn td88_formula(input: &Td88Input, g2_form: G2Form) -> f64 {
    let (s_lat, c_lat) = input.latitude_rad.sin_cos();
    Td88Day::new_unchecked(&input.weather, input.day_of_year, g2_form).eval(
        input.altitude_m / 1000.0,
        s_lat,
        c_lat,
        input.local_solar_time_rad * 24.0 / TAU,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(alt_km: f64, f: f64, lst_h: f64) -> Td88Input {
        Td88Input {
            altitude_m: alt_km * 1000.0,
            latitude_rad: 0.0,
            local_solar_time_rad: lst_h * TAU / 24.0,
            day_of_year: 80.0,
            weather: SpaceWeather {
                f107_sfu: f,
                f107_81day_sfu: f,
                kp: 3.0,
            },
        }
    }

    fn rho(alt_km: f64, f: f64, lst_h: f64) -> f64 {
        td88_density_kg_m3(&input(alt_km, f, lst_h)).unwrap()
    }

    #[test]
    fn density_falls_monotonically_with_altitude() {
        for &f in &[70.0, 150.0, 220.0] {
            for &lst in &[3.0, 14.0] {
                let mut prev = f64::INFINITY;
                for k in 0..=60 {
                    let h = 150.0 + 10.0 * f64::from(k);
                    let r = rho(h, f, lst);
                    assert!(r > 0.0 && r < prev, "F={f} t={lst} h={h}: {r} !< {prev}");
                    prev = r;
                }
            }
        }
    }

    #[test]
    fn density_rises_with_solar_flux() {
        for &h in &[200.0, 400.0, 600.0, 750.0] {
            let mut prev = 0.0;
            for k in 0..=8 {
                let f = 60.0 + 20.0 * f64::from(k);
                let r = rho(h, f, 14.0);
                assert!(r > prev, "h={h} F={f}");
                prev = r;
            }
        }
        // Daily flux above the 81-day mean raises the density through f_x.
        let mut i = input(400.0, 150.0, 14.0);
        let base = td88_density_kg_m3(&i).unwrap();
        i.weather.f107_sfu = 180.0;
        assert!((td88_density_kg_m3(&i).unwrap() / base - (1.0 + 0.007 * 30.0)).abs() < 1e-12);
    }

    #[test]
    fn day_night_asymmetry_peaks_in_the_afternoon() {
        // Diurnal bulge: maximum near 14–15 h local solar time, minimum before dawn.
        for &h in &[400.0, 750.0] {
            let samples: Vec<(f64, f64)> = (0..96)
                .map(|k| f64::from(k) * 0.25)
                .map(|t| (t, rho(h, 150.0, t)))
                .collect();
            let (t_max, r_max) = samples
                .iter()
                .cloned()
                .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let (t_min, r_min) = samples
                .iter()
                .cloned()
                .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            assert!((12.0..=17.0).contains(&t_max), "h={h}: max at {t_max} h");
            assert!((1.0..=7.0).contains(&t_min), "h={h}: min at {t_min} h");
            // Day/night ratio: measured 2.36 at 400 km and 2.37 at 750 km (MSIS: 2.3, 5.4).
            let ratio = r_max / r_min;
            let (lo, hi) = if h < 500.0 { (1.4, 3.0) } else { (1.8, 6.0) };
            assert!((lo..=hi).contains(&ratio), "h={h}: day/night {ratio}");
        }
    }

    /// NRLMSISE-00 daily-mean densities (kg/m³), frozen fixture: pymsis 0.13.0,
    /// `version=0`, 2002-03-21 (d = 80), latitude 0, longitude 0, 48 half-hourly UT
    /// samples (which sweep local solar time), F10.7 = 81-day mean = F, all Ap = 15
    /// (Kp ≈ 3). Columns: F10.7 (sfu), altitude (km), ρ.
    const MSIS_DAILY_MEAN: [(f64, f64, f64); 12] = [
        (70.0, 400.0, 1.060e-12),
        (70.0, 600.0, 2.566e-14),
        (70.0, 700.0, 7.996e-15),
        (70.0, 750.0, 5.357e-15),
        (150.0, 400.0, 5.114e-12),
        (150.0, 600.0, 2.547e-13),
        (150.0, 700.0, 7.015e-14),
        (150.0, 750.0, 3.933e-14),
        (200.0, 400.0, 9.086e-12),
        (200.0, 600.0, 6.037e-13),
        (200.0, 700.0, 1.832e-13),
        (200.0, 750.0, 1.051e-13),
    ];

    fn daily_mean(h_km: f64, f: f64, form: G2Form) -> f64 {
        (0..48)
            .map(|k| td88_density_with_g2_kg_m3(&input(h_km, f, f64::from(k) * 0.5), form).unwrap())
            .sum::<f64>()
            / 48.0
    }

    #[test]
    fn magnitudes_against_nrlmsise00_reference_points() {
        // Two empirical models fitted to different drag data differ by factors of ~1.5–3
        // at 600–750 km, so the tolerance is a factor: ×[0.8, 2.5] for F10.7 ≥ 150,
        // ×[0.8, 4] at solar minimum (TD88 with these constants is flat at low flux).
        // Measured (g2 = f_m + a4): ×1.25–2.19 for F ≥ 150, ×1.38–3.59 at F = 70.
        for &(f, h, msis) in &MSIS_DAILY_MEAN {
            let q = daily_mean(h, f, G2Form::FmPlusA4) / msis;
            let hi = if f >= 150.0 { 2.5 } else { 4.0 };
            assert!((0.8..=hi).contains(&q), "F={f} h={h}: TD88/MSIS = {q}");
            // The printed g2 sits lower, never higher.
            let q_printed = daily_mean(h, f, G2Form::AsPrintedFmOver2PlusA4) / msis;
            assert!(
                q_printed < q && q_printed > 0.5,
                "F={f} h={h}: printed {q_printed}"
            );
        }
    }

    #[test]
    fn solar_cycle_contrast_is_nearer_msis_with_fm_plus_a4() {
        // The reason g2 = f_m + a4 is the default: ρ(F=200)/ρ(F=70) is closer to
        // NRLMSISE-00's (19.6 at 750 km, 8.6 at 400 km) than with the printed form.
        for &(h, i_lo, i_hi) in &[(400.0, 0usize, 8usize), (750.0, 3, 11)] {
            let msis = MSIS_DAILY_MEAN[i_hi].2 / MSIS_DAILY_MEAN[i_lo].2;
            let contrast = |form| daily_mean(h, 200.0, form) / daily_mean(h, 70.0, form);
            let published = contrast(G2Form::FmPlusA4);
            let printed = contrast(G2Form::AsPrintedFmOver2PlusA4);
            assert!(
                printed < published && published < msis,
                "h={h}: {printed} {published} {msis}"
            );
        }
    }

    #[test]
    fn regression_pins_td88_values() {
        // Our own TD88 values (corrected form, g2 = f_m + a4) at fixed inputs, pinned to
        // catch accidental changes (cross-checked with an independent Python
        // transcription): d = 80, φ = 0, Kp = 3, F = F_b = 150, t = 14 h and 3 h.
        let expected = [
            (rho(400.0, 150.0, 14.0), 9.851_185e-12),
            (rho(750.0, 150.0, 14.0), 1.302_917e-13),
            (rho(750.0, 150.0, 3.0), 5.671_779e-14),
            (rho(150.0, 150.0, 14.0), 2.164_789e-9),
        ];
        for (got, want) in expected {
            assert!((got / want - 1.0).abs() < 1e-6, "{got:e} vs {want:e}");
        }
    }

    #[test]
    fn g2_choice_matters_and_as_printed_flattens_the_solar_cycle() {
        let ratio = |form: G2Form, h: f64| {
            let hi = td88_density_with_g2_kg_m3(&input(h, 200.0, 14.0), form).unwrap();
            let lo = td88_density_with_g2_kg_m3(&input(h, 70.0, 14.0), form).unwrap();
            hi / lo
        };
        for &h in &[400.0, 750.0] {
            let published = ratio(G2Form::FmPlusA4, h);
            let printed = ratio(G2Form::AsPrintedFmOver2PlusA4, h);
            assert!(published > printed, "h={h}: {published} vs {printed}");
        }
        assert!(ratio(G2Form::FmPlusA4, 750.0) > 7.0);
    }

    #[test]
    fn out_of_range_is_an_error_and_extrapolation_is_flagged() {
        let low = input(149.0, 150.0, 12.0);
        assert!(matches!(
            td88_density_kg_m3(&low),
            Err(AtmosphereError::AltitudeOutOfRange { .. })
        ));
        let high = input(780.0, 150.0, 12.0);
        assert!(matches!(
            td88_density_kg_m3(&high),
            Err(AtmosphereError::AltitudeOutOfRange { .. })
        ));
        let est = td88_density_extrapolated(&high, 900_000.0).unwrap();
        assert!(est.extrapolated && est.rho_kg_m3 > 0.0 && est.rho_kg_m3 < rho(750.0, 150.0, 12.0));
        let inside = td88_density_extrapolated(&input(700.0, 150.0, 12.0), 900_000.0).unwrap();
        assert!(!inside.extrapolated);
        assert!(td88_density_extrapolated(&input(950.0, 150.0, 12.0), 900_000.0).is_err());
        assert!(td88_density_extrapolated(&input(1200.0, 150.0, 12.0), 5e6).is_err());
        assert!(td88_density_extrapolated(&low, 900_000.0).is_err());
        let mut bad = input(400.0, 150.0, 12.0);
        bad.weather.kp = 12.0;
        assert!(matches!(
            td88_density_kg_m3(&bad),
            Err(AtmosphereError::InvalidInput { name: "kp", .. })
        ));
    }

    #[test]
    fn td88_day_at_position_equals_the_pointwise_model() {
        let w = SpaceWeather {
            f107_sfu: 180.0,
            f107_81day_sfu: 170.0,
            kp: 4.0,
        };
        let epoch = Epoch::from_gregorian_utc(2002, 2, 14, 6, 0, 0.0);
        let day = Td88Day::new(&w, day_of_year(epoch), G2Form::FmPlusA4).unwrap();
        let sun_ra = sun_position(epoch).ra_rad;
        for &(x, y, z) in &[
            (6.9e6, 1.5e6, 2.0e6),
            (-6.0e6, 2.0e6, -2.9e6),
            (1e3, -7.1e6, 1e5),
        ] {
            let r = Vector3::new(x, y, z);
            let a = day.density_at_position(&r, sun_ra, 1e6).unwrap();
            let b = td88_density_extrapolated(&td88_input_at_position(&r, epoch, w), 1e6).unwrap();
            assert!(
                (a.rho_kg_m3 / b.rho_kg_m3 - 1.0).abs() < 1e-12,
                "{a:?} {b:?}"
            );
            assert_eq!(a.extrapolated, b.extrapolated);
        }
        let bad = SpaceWeather { kp: -1.0, ..w };
        assert!(Td88Day::new(&bad, 10.0, G2Form::FmPlusA4).is_err());
    }

    #[test]
    fn day_of_year_from_epochs() {
        assert!((day_of_year(Epoch::from_gregorian_utc(1993, 1, 1, 0, 0, 0.0)) - 1.0).abs() < 1e-9);
        assert!(
            (day_of_year(Epoch::from_gregorian_utc(1993, 7, 24, 12, 0, 0.0)) - 205.5).abs() < 1e-9
        );
        assert!(
            (day_of_year(Epoch::from_gregorian_utc(2002, 3, 12, 0, 0, 0.0)) - 71.0).abs() < 1e-9
        );
        assert!(
            (day_of_year(Epoch::from_gregorian_utc(2000, 12, 31, 18, 0, 0.0)) - 366.75).abs()
                < 1e-9
        );
    }

    #[test]
    fn inputs_at_position() {
        // A point above the equator, directly under the Sun's right ascension: local noon.
        let epoch = Epoch::from_gregorian_utc(2002, 3, 20, 19, 16, 0.0);
        let sun = sun_position(epoch);
        let r = Vector3::new(sun.ra_rad.cos(), sun.ra_rad.sin(), 0.0) * (R_EARTH_M + 400_000.0);
        let w = SpaceWeather {
            f107_sfu: 150.0,
            f107_81day_sfu: 150.0,
            kp: 3.0,
        };
        let i = td88_input_at_position(&r, epoch, w);
        assert!((i.altitude_m - 400_000.0).abs() < 1e-6);
        assert!(i.latitude_rad.abs() < 1e-12);
        assert!((i.local_solar_time_rad - PI).abs() < 1e-12);
        assert!((i.day_of_year - 79.8028).abs() < 1e-3);
    }

    #[test]
    fn local_solar_time_is_noon_under_the_sun() {
        assert!((local_solar_time_rad(1.0, 1.0) - PI).abs() < 1e-15);
        assert!(local_solar_time_rad(1.0, 1.0 + PI).abs() < 1e-15);
        // 15° east of the sub-solar meridian: 13 h.
        let t = local_solar_time_rad(15_f64.to_radians(), 0.0) * 24.0 / TAU;
        assert!((t - 13.0).abs() < 1e-12);
    }
}
