//! The International Geomagnetic Reference Field (IGRF-14) to degree 13, and its degree-1
//! truncation, the tilted (centred) dipole.
//!
//! Potential (Schmidt semi-normalised spherical harmonics; seed 000 eq. (10); Wertz 1978
//! App. H; Alken et al. 2021):
//!
//! ```text
//! V(r, θ, φ) = a Σₙ₌₁ᴺ (a/r)ⁿ⁺¹ Σₘ₌₀ⁿ (gₙᵐ cos mφ + hₙᵐ sin mφ) Pₙᵐ(cos θ),   B = −∇V
//! B_r = Σ (n+1)(a/r)ⁿ⁺² Σ (g cos mφ + h sin mφ) Pₙᵐ
//! B_θ = −Σ (a/r)ⁿ⁺² Σ (g cos mφ + h sin mφ) dPₙᵐ/dθ
//! B_φ = −(1/sin θ) Σ (a/r)ⁿ⁺² Σ m (−g sin mφ + h cos mφ) Pₙᵐ
//! ```
//! with a = 6371.2 km, r geocentric distance, θ geocentric colatitude, φ east longitude.
//! Coefficients are in nT; results are returned in tesla.
//!
//! Coefficients come from `data/igrf14.csv` (the IAGA V-MOD IGRF-14 table, epochs
//! 1900–2030 every 5 years: definitive DGRF to 2020, IGRF 2025, and 2030 = 2025 + the
//! predicted secular variation; models before 2000 stop at degree 10 — their higher
//! coefficients are zero in the table), interpolated linearly in time between epochs as
//! IGRF prescribes. Outside 1900.0–2030.0 the model refuses ([`IgrfError::EpochOutOfRange`]).
//! For 1990–2005 (the bundled records) IGRF-14 and IGRF-13 are identical.
//!
//! The celestial → Earth-fixed rotation is a rotation by GMST about the pole
//! ([`crate::physics::time::gmst_rad`]); precession, nutation and polar motion are
//! neglected (consistent with the mean-of-date celestial frame of
//! [`crate::physics::frames`]; they shift the field pattern by < 0.01° in longitude here).
//!
//! `max_degree = 1` gives the tilted dipole of seed 000 eqs. (12)–(35) with its orientation
//! taken from g₁⁰, g₁¹, h₁¹ (ERRATA 3–4): B = (a³ B₀ / r³)[k̂_m − 3(r̂·k̂_m) r̂], where
//! B₀ = √(g₁⁰² + g₁¹² + h₁¹²) and k̂_m points to the northern geomagnetic pole.

use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

/// IGRF reference radius a (m): 6371.2 km (Alken et al. 2021).
pub const IGRF_REFERENCE_RADIUS_M: f64 = 6_371_200.0;
/// Highest degree of the IGRF.
pub const IGRF_MAX_DEGREE: usize = 13;

/// The bundled coefficient table (`data/igrf14.csv`, embedded at compile time).
pub const IGRF_CSV: &str = include_str!("../../data/igrf14.csv");

const NT_TO_T: f64 = 1e-9;
const N_COEF: usize = (IGRF_MAX_DEGREE + 1) * (IGRF_MAX_DEGREE + 1);

/// Errors of the IGRF model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IgrfError {
    /// The coefficient table could not be parsed.
    #[error("IGRF coefficient table, line {line}: {reason}")]
    Parse {
        /// 1-based line number in the table.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The requested epoch lies outside the table's epochs.
    #[error("epoch {year} (decimal year) outside the IGRF table's {min_year}–{max_year}")]
    EpochOutOfRange {
        /// Requested epoch (decimal year).
        year: f64,
        /// First epoch of the table (decimal year).
        min_year: f64,
        /// Last epoch of the table (decimal year).
        max_year: f64,
    },
    /// A degree outside 1..=13 was requested.
    #[error("IGRF degree {degree} outside 1..=13")]
    BadDegree {
        /// The requested maximum degree.
        degree: usize,
    },
}

#[inline]
fn idx(n: usize, m: usize) -> usize {
    n * (IGRF_MAX_DEGREE + 1) + m
}

/// The IGRF coefficient table: g and h at each epoch (nT).
#[derive(Debug, Clone, PartialEq)]
pub struct IgrfModel {
    epochs_year: Vec<f64>,
    /// Per epoch, g[idx(n, m)] (nT).
    g: Vec<Vec<f64>>,
    /// Per epoch, h[idx(n, m)] (nT).
    h: Vec<Vec<f64>>,
}

impl IgrfModel {
    /// Parses the CSV table of `data/igrf14.csv`: `#` comment lines, a header
    /// `n,m,coef,<year>,<year>,…`, then one row per coefficient `n,m,g|h,<nT>…`.
    pub fn from_csv(text: &str) -> Result<Self, IgrfError> {
        let mut epochs: Option<Vec<f64>> = None;
        let mut g: Vec<Vec<f64>> = Vec::new();
        let mut h: Vec<Vec<f64>> = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line_no = k + 1;
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let bad = |reason: String| IgrfError::Parse {
                line: line_no,
                reason,
            };
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let Some(ep) = epochs.as_ref() else {
                if fields.len() < 4 || fields[0] != "n" {
                    return Err(bad("expected header n,m,coef,<years…>".into()));
                }
                let years = fields[3..]
                    .iter()
                    .map(|s| {
                        s.parse::<f64>()
                            .map_err(|e| bad(format!("epoch {s:?}: {e}")))
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                if years.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(bad("epochs must increase".into()));
                }
                g = vec![vec![0.0; N_COEF]; years.len()];
                h = vec![vec![0.0; N_COEF]; years.len()];
                epochs = Some(years);
                continue;
            };
            if fields.len() != 3 + ep.len() {
                return Err(bad(format!(
                    "expected {} fields, found {}",
                    3 + ep.len(),
                    fields.len()
                )));
            }
            let n: usize = fields[0].parse().map_err(|e| bad(format!("degree: {e}")))?;
            let m: usize = fields[1].parse().map_err(|e| bad(format!("order: {e}")))?;
            if n == 0 || n > IGRF_MAX_DEGREE || m > n {
                return Err(bad(format!("(n, m) = ({n}, {m}) out of range")));
            }
            let target = match fields[2] {
                "g" => &mut g,
                "h" if m > 0 => &mut h,
                other => {
                    return Err(bad(format!(
                        "coefficient kind {other:?} (g, or h with m > 0)"
                    )));
                }
            };
            for (e, s) in fields[3..].iter().enumerate() {
                target[e][idx(n, m)] = s
                    .parse::<f64>()
                    .map_err(|err| bad(format!("value {s:?}: {err}")))?;
            }
        }
        let epochs_year = epochs.ok_or(IgrfError::Parse {
            line: 0,
            reason: "no header".into(),
        })?;
        Ok(Self { epochs_year, g, h })
    }

    /// The bundled IGRF-14 table (epochs 1900–2030).
    pub fn bundled() -> Result<Self, IgrfError> {
        Self::from_csv(IGRF_CSV)
    }

    /// The degree-1 (dipole) coefficients at each epoch of the table:
    /// (decimal year, g₁⁰, g₁¹, h₁¹) in nT.
    pub fn dipole_epochs(&self) -> Vec<(f64, f64, f64, f64)> {
        self.epochs_year
            .iter()
            .enumerate()
            .map(|(k, &y)| {
                (
                    y,
                    self.g[k][idx(1, 0)],
                    self.g[k][idx(1, 1)],
                    self.h[k][idx(1, 1)],
                )
            })
            .collect()
    }

    /// First and last epoch of the table (decimal years).
    pub fn epoch_range_year(&self) -> (f64, f64) {
        (
            self.epochs_year[0],
            self.epochs_year[self.epochs_year.len() - 1],
        )
    }

    /// Coefficients at a decimal year, interpolated linearly between the table's epochs,
    /// truncated at `max_degree` (1 = tilted dipole, 13 = full IGRF).
    pub fn at_year(&self, year: f64, max_degree: usize) -> Result<IgrfCoefficients, IgrfError> {
        if !(1..=IGRF_MAX_DEGREE).contains(&max_degree) {
            return Err(IgrfError::BadDegree { degree: max_degree });
        }
        let (lo, hi) = self.epoch_range_year();
        if !(lo..=hi).contains(&year) || !year.is_finite() {
            return Err(IgrfError::EpochOutOfRange {
                year,
                min_year: lo,
                max_year: hi,
            });
        }
        let mut k = 0;
        while k + 2 < self.epochs_year.len() && year > self.epochs_year[k + 1] {
            k += 1;
        }
        let (y0, y1) = (
            self.epochs_year[k],
            self.epochs_year
                .get(k + 1)
                .copied()
                .unwrap_or(self.epochs_year[k]),
        );
        let f = if y1 > y0 {
            (year - y0) / (y1 - y0)
        } else {
            0.0
        };
        let lerp = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + f * (y - x)).collect()
        };
        let k1 = (k + 1).min(self.epochs_year.len() - 1);
        let mut g = lerp(&self.g[k], &self.g[k1]);
        let mut h = lerp(&self.h[k], &self.h[k1]);
        for n in (max_degree + 1)..=IGRF_MAX_DEGREE {
            for m in 0..=n {
                g[idx(n, m)] = 0.0;
                h[idx(n, m)] = 0.0;
            }
        }
        Ok(IgrfCoefficients::new(g, h, max_degree))
    }
}

/// Decimal year of a Julian date (UTC): 2000.0 + (JD − 2451544.5)/365.25.
///
/// A uniform year of 365.25 days; within a year this differs from the calendar fraction by
/// < 1 day, i.e. < 0.2 nT of secular change here.
pub fn decimal_year_from_jd(jd_utc: f64) -> f64 {
    2000.0 + (jd_utc - 2_451_544.5) / 365.25
}

/// IGRF coefficients at one epoch, with the Schmidt factors folded in, ready to synthesise
/// the field.
#[derive(Debug, Clone, PartialEq)]
pub struct IgrfCoefficients {
    /// g·S (nT), Gauss-normalised.
    gs: Vec<f64>,
    /// h·S (nT), Gauss-normalised.
    hs: Vec<f64>,
    /// Raw Schmidt g (nT), kept for the dipole.
    g: Vec<f64>,
    h: Vec<f64>,
    max_degree: usize,
    /// K^{n,m} recursion constants.
    k_rec: Vec<f64>,
}

impl IgrfCoefficients {
    fn new(g: Vec<f64>, h: Vec<f64>, max_degree: usize) -> Self {
        // Schmidt factors S_{n,m} (Wertz 1978, App. H, eqs. H-15): S_{0,0} = 1,
        // S_{n,0} = S_{n−1,0}(2n−1)/n, S_{n,m} = S_{n,m−1}·√((n−m+1)(δ_{m1}+1)/(n+m)).
        let mut s = vec![0.0; N_COEF];
        let mut k_rec = vec![0.0; N_COEF];
        s[idx(0, 0)] = 1.0;
        for n in 1..=IGRF_MAX_DEGREE {
            s[idx(n, 0)] = s[idx(n - 1, 0)] * (2 * n - 1) as f64 / n as f64;
            for m in 1..=n {
                let delta = if m == 1 { 2.0 } else { 1.0 };
                s[idx(n, m)] =
                    s[idx(n, m - 1)] * (((n - m + 1) as f64 * delta) / (n + m) as f64).sqrt();
            }
            for m in 0..=n {
                if n > 1 {
                    let (nf, mf) = (n as f64, m as f64);
                    k_rec[idx(n, m)] =
                        ((nf - 1.0).powi(2) - mf * mf) / ((2.0 * nf - 1.0) * (2.0 * nf - 3.0));
                }
            }
        }
        let gs = g.iter().zip(&s).map(|(a, b)| a * b).collect();
        let hs = h.iter().zip(&s).map(|(a, b)| a * b).collect();
        Self {
            gs,
            hs,
            g,
            h,
            max_degree,
            k_rec,
        }
    }

    /// Highest degree used in the synthesis.
    pub fn max_degree(&self) -> usize {
        self.max_degree
    }

    /// The Gauss-normalised coefficients g·S and h·S (nT) the synthesis of
    /// [`Self::field_spherical_t`] uses, indexed by (n, m) as there, and its degree: all
    /// that the field of these coefficients depends on.
    pub fn synthesis_coefficients_nt(&self) -> (&[f64], &[f64], usize) {
        (&self.gs, &self.hs, self.max_degree)
    }

    /// Field in geocentric spherical components (B_r, B_θ, B_φ) in tesla at geocentric
    /// distance `r_m`, colatitude `theta_rad` and east longitude `phi_rad`.
    ///
    /// At the geographic poles (sin θ < 1e-12) θ is moved 1e-12 rad off the pole so that
    /// B_φ stays finite (an error of < 1e-8 nT).
    pub fn field_spherical_t(&self, r_m: f64, theta_rad: f64, phi_rad: f64) -> (f64, f64, f64) {
        let nmax = self.max_degree;
        let theta = if theta_rad.sin().abs() < 1e-12 {
            theta_rad + 1e-12
        } else {
            theta_rad
        };
        let (st, ct) = theta.sin_cos();
        // Gauss-normalised P^{n,m}(θ) and dP/dθ (Wertz 1978, App. H, eqs. H-13/H-14).
        let mut p = [0.0; N_COEF];
        let mut dp = [0.0; N_COEF];
        p[idx(0, 0)] = 1.0;
        for n in 1..=nmax {
            for m in 0..=n {
                let i = idx(n, m);
                if n == m {
                    p[i] = st * p[idx(n - 1, m - 1)];
                    dp[i] = st * dp[idx(n - 1, m - 1)] + ct * p[idx(n - 1, m - 1)];
                } else if n == 1 {
                    // n = 1, m = 0
                    p[i] = ct;
                    dp[i] = -st;
                } else {
                    let kk = self.k_rec[i];
                    let (p2, dp2) = if m + 2 <= n {
                        (p[idx(n - 2, m)], dp[idx(n - 2, m)])
                    } else {
                        (0.0, 0.0)
                    };
                    p[i] = ct * p[idx(n - 1, m)] - kk * p2;
                    dp[i] = ct * dp[idx(n - 1, m)] - st * p[idx(n - 1, m)] - kk * dp2;
                }
            }
        }
        let ratio = IGRF_REFERENCE_RADIUS_M / r_m;
        let mut cos_m = [0.0; IGRF_MAX_DEGREE + 1];
        let mut sin_m = [0.0; IGRF_MAX_DEGREE + 1];
        let (s1, c1) = phi_rad.sin_cos();
        cos_m[0] = 1.0;
        for m in 1..=nmax {
            cos_m[m] = cos_m[m - 1] * c1 - sin_m[m - 1] * s1;
            sin_m[m] = sin_m[m - 1] * c1 + cos_m[m - 1] * s1;
        }
        let (mut br, mut bt, mut bp) = (0.0, 0.0, 0.0);
        let mut rn = ratio * ratio; // (a/r)^{n+2} starts at n = 1 → (a/r)^3
        for n in 1..=nmax {
            rn *= ratio;
            let (mut sr, mut st_, mut sp) = (0.0, 0.0, 0.0);
            for m in 0..=n {
                let i = idx(n, m);
                let (g, h) = (self.gs[i], self.hs[i]);
                let gc = g * cos_m[m] + h * sin_m[m];
                sr += gc * p[i];
                st_ += gc * dp[i];
                sp += m as f64 * (-g * sin_m[m] + h * cos_m[m]) * p[i];
            }
            br += (n as f64 + 1.0) * rn * sr;
            bt -= rn * st_;
            bp -= rn * sp;
        }
        (br * NT_TO_T, bt * NT_TO_T, bp / st * NT_TO_T)
    }

    /// Field vector (T) in Earth-fixed Cartesian components at the Earth-fixed position
    /// `r_ecef_m` (m): B = B_r r̂ + B_θ θ̂ + B_φ φ̂ with r̂ = (sθcφ, sθsφ, cθ),
    /// θ̂ = (cθcφ, cθsφ, −sθ), φ̂ = (−sφ, cφ, 0).
    pub fn field_ecef_t(&self, r_ecef_m: &Vector3<f64>) -> Vector3<f64> {
        let r = r_ecef_m.norm();
        let theta = (r_ecef_m.x.hypot(r_ecef_m.y)).atan2(r_ecef_m.z);
        let phi = r_ecef_m.y.atan2(r_ecef_m.x);
        let (br, bt, bp) = self.field_spherical_t(r, theta, phi);
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        Vector3::new(
            br * st * cp + bt * ct * cp - bp * sp,
            br * st * sp + bt * ct * sp + bp * cp,
            br * ct - bt * st,
        )
    }

    /// Field vector (T) in the celestial frame at the celestial position `r_eci_m` (m),
    /// with the Earth rotated by `gmst_rad` (Earth-fixed = R₃(GMST)·celestial).
    pub fn field_eci_t(&self, r_eci_m: &Vector3<f64>, gmst_rad: f64) -> Vector3<f64> {
        let rot = dcm_ecef_from_eci(gmst_rad);
        rot.transpose() * self.field_ecef_t(&(rot * r_eci_m))
    }

    /// Unit vector k̂_m (Earth-fixed) to the northern geomagnetic pole of the degree-1
    /// terms: k̂_m = −(g₁¹, h₁¹, g₁⁰)/B₀, and B₀ = √(g₁⁰² + g₁¹² + h₁¹²) (T).
    ///
    /// ERRATA 4: tilt β = acos(k̂_m,z) ≈ 10.7° and pole longitude ≈ −71.3° for 1993.7.
    pub fn dipole_pole_ecef(&self) -> (Vector3<f64>, f64) {
        let v = Vector3::new(self.g[idx(1, 1)], self.h[idx(1, 1)], self.g[idx(1, 0)]);
        let b0 = v.norm();
        (-v / b0, b0 * NT_TO_T)
    }
}

/// Rotation from the celestial (mean of date) frame to the Earth-fixed frame:
/// R₃(GMST), v_ecef = M·v_eci (polar motion and the equation of the equinoxes neglected).
pub fn dcm_ecef_from_eci(gmst_rad: f64) -> Matrix3<f64> {
    let (s, c) = gmst_rad.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> IgrfModel {
        IgrfModel::bundled().expect("bundled table parses")
    }

    /// Reference values computed with the independent Python implementation ppigrf 2.1.0
    /// (`ppigrf.igrf_gc(r_km, theta_deg, phi_deg, date)`; IGRF13.shc for 1995/2000, its
    /// default IGRF14.shc for 2020/2025, identical where both define the epoch), in nT:
    /// (decimal year, r km, colatitude °, east longitude °, B_r, B_θ, B_φ).
    /// Exact model epochs, so no time-interpolation convention enters.
    const PPIGRF: [(f64, f64, f64, f64, f64, f64, f64); 10] = [
        (
            2025.0,
            7133.4,
            65.0,
            -45.0,
            -17191.047362827136,
            -19519.209426086585,
            -4623.698430873197,
        ),
        (
            2020.0,
            7133.4,
            100.0,
            120.0,
            18575.731490763406,
            -25536.61682706623,
            387.82188720760996,
        ),
        (
            1995.0,
            7139.6,
            60.0,
            30.0,
            -20091.74311126454,
            -21496.329526826026,
            494.84448688387465,
        ),
        (
            1995.0,
            6900.0,
            115.0,
            -71.3,
            7445.6114417588105,
            -18507.56589667223,
            375.45938429559874,
        ),
        (
            1995.0,
            7500.0,
            90.0,
            200.0,
            198.05892666162003,
            -19696.97130839733,
            3552.468749230135,
        ),
        (
            1995.0,
            6371.2,
            10.0,
            123.0,
            -57842.170343350466,
            -2573.754959016008,
            -10.332817013212207,
        ),
        (
            2000.0,
            7139.6,
            60.0,
            30.0,
            -20205.884563246087,
            -21477.466253246497,
            609.0949544954708,
        ),
        (
            2000.0,
            6900.0,
            115.0,
            -71.3,
            7508.353687984869,
            -18265.67910640185,
            179.34280021572954,
        ),
        (
            2000.0,
            7500.0,
            90.0,
            200.0,
            326.57980071805105,
            -19622.871755735072,
            3493.6956171182924,
        ),
        (
            2000.0,
            6371.2,
            10.0,
            123.0,
            -57880.28612852575,
            -2470.043628268745,
            -68.61301471710112,
        ),
    ];

    #[test]
    fn val_matches_ppigrf_at_model_epochs() {
        // Tolerance 1e-6 nT: both are exact syntheses of the same coefficients; only
        // floating-point round-off differs.
        let m = model();
        for &(year, r_km, th, ph, br, bt, bp) in &PPIGRF {
            let c = m.at_year(year, 13).unwrap();
            let (r, t, p) = c.field_spherical_t(r_km * 1e3, th.to_radians(), ph.to_radians());
            for (ours, theirs) in [(r, br), (t, bt), (p, bp)] {
                assert!(
                    (ours * 1e9 - theirs).abs() < 1e-6,
                    "{year} {r_km} {th} {ph}: {} vs {theirs}",
                    ours * 1e9
                );
            }
        }
    }

    #[test]
    fn val_matches_ppigrf_between_epochs() {
        // ppigrf 2.1.0 interpolates linearly in calendar time, we in uniform decimal
        // years: for 1993-08-15 and 2002-02-20 the two fractions differ by < 1e-3 of the
        // 5-year interval, i.e. < 0.1 nT of secular change. Tolerance 0.5 nT.
        let m = model();
        type Case = (i32, u32, u32, f64, f64, f64, f64, f64, f64);
        let cases: [Case; 2] = [
            (
                1993,
                8,
                15,
                7139.6,
                60.0,
                30.0,
                -20068.79301857868,
                -21500.97545184989,
                469.0128206377876,
            ),
            (
                2002,
                2,
                20,
                6900.0,
                115.0,
                -71.3,
                7528.103295388573,
                -18160.096014642106,
                95.44675589568669,
            ),
        ];
        for (y, mo, d, r_km, th, ph, br, bt, bp) in cases {
            let jd = crate::physics::time::Epoch::from_gregorian_utc(y, mo, d, 0, 0, 0.0).jd_utc();
            let c = m.at_year(decimal_year_from_jd(jd), 13).unwrap();
            let (r, t, p) = c.field_spherical_t(r_km * 1e3, th.to_radians(), ph.to_radians());
            for (ours, theirs) in [(r, br), (t, bt), (p, bp)] {
                assert!(
                    (ours * 1e9 - theirs).abs() < 0.5,
                    "{y}: {} vs {theirs}",
                    ours * 1e9
                );
            }
        }
    }

    #[test]
    fn degree_one_is_the_tilted_dipole_closed_form() {
        // Seed 000 eq. (21) with ERRATA 3: B = (a³B₀/r³)[k̂_m − 3(r̂·k̂_m)r̂].
        let c = model().at_year(1993.6, 1).unwrap();
        let (k_m, b0) = c.dipole_pole_ecef();
        for &(x, y, z) in &[
            (7.1e6, 0.3e6, 1.0e6),
            (-2.0e6, 6.5e6, -2.5e6),
            (1.0, 2.0, 7.0e6),
        ] {
            let r: Vector3<f64> = Vector3::new(x, y, z);
            let rh = r.normalize();
            let closed =
                (IGRF_REFERENCE_RADIUS_M / r.norm()).powi(3) * b0 * (k_m - 3.0 * rh.dot(&k_m) * rh);
            let ours = c.field_ecef_t(&r);
            assert!(
                (ours - closed).norm() < 1e-12 * closed.norm().max(1e-9),
                "{ours} vs {closed}"
            );
        }
    }

    #[test]
    fn dipole_orientation_matches_errata_4() {
        // ERRATA 4: β ≈ 10.7°, pole longitude ≈ −71.3° for 1993.7; ≈ 10.4°, −71.7° for 2002.2.
        for (year, beta, lon) in [(1993.7, 10.7, -71.3), (2002.2, 10.4, -71.7)] {
            let (k_m, _) = model().at_year(year, 1).unwrap().dipole_pole_ecef();
            let b = k_m.z.acos().to_degrees();
            let l = k_m.y.atan2(k_m.x).to_degrees();
            assert!(
                (b - beta).abs() < 0.06 && (l - lon).abs() < 0.1,
                "{year}: β {b}, λ {l}"
            );
        }
    }

    #[test]
    fn field_is_curl_free_gradient_consistency() {
        // B = −∇V: a numerical check that the Cartesian field integrates consistently:
        // the line integral of B around a small closed loop vanishes (curl B = 0 outside
        // the sources), to finite-difference accuracy.
        let c = model().at_year(2002.1, 13).unwrap();
        let center = Vector3::new(4.0e6, 5.0e6, 2.5e6);
        let (u, v) = (Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 0.6, 0.8));
        let rad = 5.0e4;
        let nseg = 400;
        let mut circ = 0.0;
        for k in 0..nseg {
            let a0 = std::f64::consts::TAU * k as f64 / nseg as f64;
            let a1 = std::f64::consts::TAU * (k + 1) as f64 / nseg as f64;
            let p0 = center + rad * (a0.cos() * u + a0.sin() * v);
            let p1 = center + rad * (a1.cos() * u + a1.sin() * v);
            let mid = center + rad * (((a0 + a1) / 2.0).cos() * u + ((a0 + a1) / 2.0).sin() * v);
            circ += c.field_ecef_t(&mid).dot(&(p1 - p0));
        }
        let scale = c.field_ecef_t(&center).norm() * std::f64::consts::TAU * rad;
        assert!(
            circ.abs() < 1e-6 * scale,
            "circulation {circ} vs scale {scale}"
        );
    }

    #[test]
    fn eci_rotation_is_consistent() {
        let c = model().at_year(1993.6, 13).unwrap();
        let r = Vector3::new(3.0e6, -6.0e6, 2.0e6);
        let g = 1.234;
        let b_eci = c.field_eci_t(&r, g);
        let rot = dcm_ecef_from_eci(g);
        assert!((rot * b_eci - c.field_ecef_t(&(rot * r))).norm() < 1e-18);
        // The Earth-fixed x axis is at celestial right ascension GMST.
        assert!(
            (rot.transpose() * Vector3::x() - Vector3::new(g.cos(), g.sin(), 0.0)).norm() < 1e-15
        );
    }

    #[test]
    fn refuses_out_of_range() {
        let m = model();
        assert!(matches!(
            m.at_year(1899.9, 13),
            Err(IgrfError::EpochOutOfRange { .. })
        ));
        // The table reaches 2030 (IGRF-14's predicted secular variation): a service
        // running today has its field.
        assert!(m.at_year(2026.95, 13).is_ok());
        assert_eq!(m.epoch_range_year(), (1900.0, 2030.0));
        assert!(matches!(
            m.at_year(2030.1, 13),
            Err(IgrfError::EpochOutOfRange { .. })
        ));
        assert!(matches!(
            m.at_year(2000.0, 14),
            Err(IgrfError::BadDegree { .. })
        ));
        assert!(IgrfModel::from_csv("n,m,coef,2000\n1,0,x,3\n").is_err());
        assert!(IgrfModel::from_csv("n,m,coef,2000\n1,0,g\n").is_err());
    }
}
