//! The figures an operator reads from a predicted state's uncertainty, computed once for
//! every model that gives one: the axis covariance in the local tangent plane (east =
//! increasing α, north = increasing δ; rad²) and the variance of W.
//!
//! - [`cone_half_angle_rad`]: radius of the circle centred on the predicted axis that
//!   holds a given probability of the 2-D Gaussian axis error, exact for an anisotropic
//!   covariance;
//! - [`sun_aspect_sigma_rad`]: σ of the solar aspect θ' = acos(k̂·ŝ), linearised;
//! - [`probability_outside_band`]: probability that θ' lies outside [θ'_min, θ'_max];
//! - [`normal_cdf`]: the standard normal distribution function.

use crate::physics::frames::unit_vector_from_ra_dec;
use nalgebra::{Matrix2, Vector3};

/// Nodes of the periodic trapezoid rule in [`probability_inside_circle`] (spectrally
/// accurate for the smooth periodic integrand: < 1e-12 for axis ratios up to 100).
const CIRCLE_QUADRATURE_NODES: usize = 512;

/// `x` with negative rounding clipped to 0; NaN stays NaN (`f64::max` would give 0, a
/// certainty).
fn clip_negative(x: f64) -> f64 {
    if x < 0.0 { 0.0 } else { x }
}

/// Eigenvalues (λ₁ ≥ λ₂ ≥ 0) of a symmetric 2×2 covariance (negative rounding clipped);
/// both NaN when an entry is not finite (no figure is derived from such a covariance).
pub fn covariance_eigenvalues(cov: &[[f64; 2]; 2]) -> (f64, f64) {
    if cov.iter().flatten().any(|c| !c.is_finite()) {
        return (f64::NAN, f64::NAN);
    }
    let m = Matrix2::new(cov[0][0], cov[0][1], cov[1][0], cov[1][1]);
    let e = m.symmetric_eigenvalues();
    let (a, b) = (clip_negative(e[0]), clip_negative(e[1]));
    if a >= b { (a, b) } else { (b, a) }
}

/// Probability that a zero-mean 2-D Gaussian with covariance `cov` lies within radius
/// `radius` of its mean.
///
/// In whitened polar coordinates x = (√λ₁ ρ cos ψ, √λ₂ ρ sin ψ), ρ² is χ²₂ (exponential
/// with mean 2) and independent of ψ uniform, so
///
/// ```text
/// P(|x| ≤ r) = 1 − (1/2π) ∫₀^{2π} exp(−r² / (2 s(ψ))) dψ,   s(ψ) = λ₁ cos²ψ + λ₂ sin²ψ
/// ```
/// evaluated with the periodic trapezoid rule. Isotropic case: 1 − exp(−r²/2σ²).
pub fn probability_inside_circle(cov: &[[f64; 2]; 2], radius: f64) -> f64 {
    let (l1, l2) = covariance_eigenvalues(cov);
    if l1.is_nan() || radius.is_nan() {
        return f64::NAN;
    }
    if radius <= 0.0 {
        return 0.0;
    }
    if l1 == 0.0 {
        return 1.0;
    }
    let n = CIRCLE_QUADRATURE_NODES;
    let r2 = radius * radius;
    let mut sum = 0.0;
    for j in 0..n {
        let psi = std::f64::consts::TAU * (j as f64 + 0.5) / n as f64;
        let s = l1 * psi.cos().powi(2) + l2 * psi.sin().powi(2);
        if s > 0.0 {
            sum += (-r2 / (2.0 * s)).exp();
        }
    }
    1.0 - sum / n as f64
}

/// Half-angle (rad) of the cone about the predicted axis that holds probability
/// `probability` (0 < p < 1) of the axis error with tangent-plane covariance `cov`
/// (rad²): the radius r with [`probability_inside_circle`] = p, by bisection between the
/// bounds √(−2 ln(1−p) λ₂) and √(−2 ln(1−p) λ₁) (the isotropic cases), to 1e-12 relative.
/// 90 % of an isotropic σ: √(−2 ln 0.1) σ ≈ 2.146 σ. NaN (never a 0° cone) for a
/// covariance that is not finite. At most π, the whole sphere: a larger flat-plane radius
/// (a covariance of tens of degrees, where the tangent plane no longer stands for the
/// sphere) says only that the axis is not known.
pub fn cone_half_angle_rad(cov: &[[f64; 2]; 2], probability: f64) -> f64 {
    let (l1, l2) = covariance_eigenvalues(cov);
    if l1.is_nan() {
        return f64::NAN;
    }
    if l1 == 0.0 || !(probability > 0.0 && probability < 1.0) {
        return 0.0;
    }
    let c = -2.0 * (1.0 - probability).ln();
    let (mut lo, mut hi) = ((c * l2).sqrt(), (c * l1).sqrt());
    // The 1-D limit (λ₂ = 0) needs more than the isotropic λ₁ radius only by ≤ 25 %
    // (1.645 vs 2.146 σ at 90 %), so √(c λ₁) bounds it above for p ≥ 0.5; widen otherwise.
    while probability_inside_circle(cov, hi) < probability {
        hi *= 1.5;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if probability_inside_circle(cov, mid) < probability {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    (0.5 * (lo + hi)).min(std::f64::consts::PI)
}

/// σ of W (rpm) from its variance (rpm²); NaN for a NaN variance.
pub fn w_sigma_rpm(w_var_rpm2: f64) -> f64 {
    clip_negative(w_var_rpm2).sqrt()
}

/// σ of θ' (rad), linearised: with the axis error x = (east, north) in the tangent plane,
/// dθ' = gᵀx, g = −(ê·ŝ, n̂·ŝ)/sin θ' (the derivative of acos(k̂·ŝ) along ê and n̂), so
/// σ² = gᵀ Σ g. At θ' = 0 or π, where θ' is not differentiable, the σ of the axis error
/// along its major axis is returned.
pub fn sun_aspect_sigma_rad(
    alpha_rad: f64,
    delta_rad: f64,
    sun_unit: &Vector3<f64>,
    cov: &[[f64; 2]; 2],
) -> f64 {
    let k = unit_vector_from_ra_dec(alpha_rad, delta_rad);
    let east = Vector3::new(-alpha_rad.sin(), alpha_rad.cos(), 0.0);
    let north = k.cross(&east);
    let sin_t = k.cross(sun_unit).norm();
    if sin_t < 1e-9 {
        return covariance_eigenvalues(cov).0.sqrt();
    }
    let g = [-east.dot(sun_unit) / sin_t, -north.dot(sun_unit) / sin_t];
    let var = g[0] * g[0] * cov[0][0] + 2.0 * g[0] * g[1] * cov[0][1] + g[1] * g[1] * cov[1][1];
    clip_negative(var).sqrt()
}

/// Probability (0…1) that θ' lies outside the band [`min_rad`, `max_rad`] when it is
/// Gaussian with mean `mean_rad` and σ `sigma_rad`: Φ((min − θ')/σ) + 1 − Φ((max − θ')/σ),
/// an edge at or beyond θ''s own range [0, π] contributing no tail (no θ' lies beyond
/// it: a band of 0°–180° is never left). σ = 0 gives 0 or 1.
pub fn probability_outside_band(mean_rad: f64, sigma_rad: f64, min_rad: f64, max_rad: f64) -> f64 {
    let min_rad = if min_rad > 0.0 {
        min_rad
    } else {
        f64::NEG_INFINITY
    };
    let max_rad = if max_rad < std::f64::consts::PI {
        max_rad
    } else {
        f64::INFINITY
    };
    if sigma_rad <= 0.0 {
        return if mean_rad < min_rad || mean_rad > max_rad {
            1.0
        } else {
            0.0
        };
    }
    (normal_cdf((min_rad - mean_rad) / sigma_rad) + normal_cdf((mean_rad - max_rad) / sigma_rad))
        .clamp(0.0, 1.0)
}

/// The standard normal distribution function Φ(x) = erfc(−x/√2)/2, with the complementary
/// error function of Press et al. 1992 (Numerical Recipes in C, 2nd ed., §6.2, `erfcc`:
/// Chebyshev fit, fractional error < 1.2e-7 everywhere).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::filter::tests::Gauss;
    use crate::physics::frames::angle_between_rad;

    /// Agreement of the exact cone with the closed form of the isotropic case.
    const CONE_TOL_REL: f64 = 1e-9;
    /// Monte Carlo tolerance on a probability from 200 000 samples (≈ 5σ of 6.7e-4).
    const MC_PROB_TOL: f64 = 0.004;

    #[test]
    fn val_isotropic_cone_is_the_chi2_2_radius() {
        // Closed form: for Σ = σ² I, P(|x| ≤ r) = 1 − exp(−r²/2σ²), so the 90 % radius is
        // √(−2 ln 0.1) σ (Rayleigh distribution).
        let sigma = 1.7e-3;
        let cov = [[sigma * sigma, 0.0], [0.0, sigma * sigma]];
        let r = cone_half_angle_rad(&cov, 0.9);
        let expect = (-2.0 * 0.1_f64.ln()).sqrt() * sigma;
        assert!(
            (r - expect).abs() < CONE_TOL_REL * expect,
            "{r} vs {expect}"
        );
        let r68 = cone_half_angle_rad(&cov, 0.68);
        let expect68 = (-2.0 * 0.32_f64.ln()).sqrt() * sigma;
        assert!((r68 - expect68).abs() < CONE_TOL_REL * expect68);
    }

    #[test]
    fn val_one_dimensional_limit_is_the_normal_quantile() {
        // Σ = diag(σ², 0): the circle holds 90 % when r = 1.6449 σ (two-sided normal).
        let sigma = 2.0e-3;
        let r = cone_half_angle_rad(&[[sigma * sigma, 0.0], [0.0, 0.0]], 0.9);
        let expect = 1.644_853_626_951_472_2 * sigma;
        assert!((r - expect).abs() < 1e-4 * expect, "{r} vs {expect}");
    }

    #[test]
    fn anisotropic_cone_holds_90_percent_of_monte_carlo_samples() {
        // Correlated, axis ratio 6: sample x = L z and count |x| ≤ r₉₀.
        let (a, b, c): (f64, f64, f64) = (4.0e-6, 1.5e-6, 1.0e-6);
        let cov = [[a, b], [b, c]];
        let l11 = a.sqrt();
        let l21 = b / l11;
        let l22 = (c - l21 * l21).sqrt();
        let r90 = cone_half_angle_rad(&cov, 0.9);
        let r68 = cone_half_angle_rad(&cov, 0.68);
        let mut g = Gauss(12345);
        let n = 200_000;
        let (mut in90, mut in68) = (0usize, 0usize);
        for _ in 0..n {
            let (z1, z2) = (g.normal(), g.normal());
            let x = [l11 * z1, l21 * z1 + l22 * z2];
            let d = (x[0] * x[0] + x[1] * x[1]).sqrt();
            in90 += usize::from(d <= r90);
            in68 += usize::from(d <= r68);
        }
        let f90 = in90 as f64 / n as f64;
        let f68 = in68 as f64 / n as f64;
        assert!((f90 - 0.9).abs() < MC_PROB_TOL, "90 % cone holds {f90}");
        assert!((f68 - 0.68).abs() < MC_PROB_TOL, "68 % cone holds {f68}");
        // The isotropic formula with the mean variance would be wrong here.
        let iso = (-2.0 * 0.1_f64.ln() * 0.5 * (a + c)).sqrt();
        assert!((iso - r90).abs() > 0.02 * r90);
    }

    #[test]
    fn val_normal_cdf_table_values() {
        // Abramowitz & Stegun 1964 Table 26.1: Φ(1) = 0.841344746, Φ(1.644854) = 0.95,
        // Φ(−2) = 0.022750132.
        for (x, p) in [
            (1.0, 0.841_344_746),
            (1.644_853_627, 0.95),
            (-2.0, 0.022_750_132),
            (0.0, 0.5),
        ] {
            assert!(
                (normal_cdf(x) - p).abs() < 2e-7,
                "Φ({x}) = {}",
                normal_cdf(x)
            );
        }
    }

    #[test]
    fn sun_aspect_sigma_matches_monte_carlo() {
        let (alpha, delta) = (278.0_f64.to_radians(), 63.0_f64.to_radians());
        let sun = unit_vector_from_ra_dec(330.0_f64.to_radians(), -10.0_f64.to_radians());
        let cov = [[4.0e-6, 1.0e-6], [1.0e-6, 2.0e-6]];
        let sigma = sun_aspect_sigma_rad(alpha, delta, &sun, &cov);
        let t0 = angle_between_rad(&unit_vector_from_ra_dec(alpha, delta), &sun);
        let k = unit_vector_from_ra_dec(alpha, delta);
        let east = Vector3::new(-alpha.sin(), alpha.cos(), 0.0);
        let north = k.cross(&east);
        let l11 = cov[0][0].sqrt();
        let l21 = cov[1][0] / l11;
        let l22 = (cov[1][1] - l21 * l21).sqrt();
        let mut g = Gauss(7);
        let n = 100_000;
        let mut var = 0.0;
        for _ in 0..n {
            let (z1, z2) = (g.normal(), g.normal());
            let kk = (k + east * (l11 * z1) + north * (l21 * z1 + l22 * z2)).normalize();
            var += (kk.dot(&sun).clamp(-1.0, 1.0).acos() - t0).powi(2);
        }
        let mc = (var / n as f64).sqrt();
        assert!(
            (mc - sigma).abs() < 0.01 * sigma,
            "MC {mc} vs linear {sigma}"
        );
    }

    #[test]
    fn a_nan_covariance_gives_nan_figures_never_a_certainty() {
        let nan = [[f64::NAN, 0.0], [0.0, 1e-6]];
        assert!(cone_half_angle_rad(&nan, 0.9).is_nan());
        assert!(probability_inside_circle(&nan, 1e-3).is_nan());
        assert!(covariance_eigenvalues(&nan).0.is_nan());
        assert!(w_sigma_rpm(f64::NAN).is_nan());
        let sun = Vector3::new(1.0, 0.0, 0.0);
        assert!(sun_aspect_sigma_rad(0.3, 0.2, &sun, &nan).is_nan());
        // A finite covariance keeps its figures; negative rounding is still clipped.
        assert_eq!(w_sigma_rpm(-1e-20), 0.0);
        assert!(cone_half_angle_rad(&[[1e-6, 0.0], [0.0, 1e-6]], 0.9) > 0.0);
    }

    #[test]
    fn band_probability_edges() {
        let d = 1.0_f64.to_radians();
        // Mean on the upper edge: half outside.
        assert!(
            (probability_outside_band(90.0 * d, 0.5 * d, 60.0 * d, 90.0 * d) - 0.5).abs() < 1e-7
        );
        // Two σ inside both edges: 2 × 2.275 %.
        let p = probability_outside_band(75.0 * d, 7.5 * d, 60.0 * d, 90.0 * d);
        assert!((p - 2.0 * 0.022_750_132).abs() < 1e-6, "{p}");
        assert_eq!(
            probability_outside_band(75.0 * d, 0.0, 60.0 * d, 90.0 * d),
            0.0
        );
    }
}
