//! The uncertainty of one predicted row, computed once here for every model whose
//! prediction carries a covariance ([`StateUncertainty`]); the engine's rows, the store,
//! the API, the command line, the nightly alerts and products all read these figures.
//!
//! From the axis covariance Σ in the local tangent plane (east = increasing α, north =
//! increasing δ; rad²) and the variance of W (rpm²):
//! - the half-angle of the cone about the predicted axis that holds
//!   [`CONE_PROBABILITY`] of the axis error (exact for an anisotropic Σ; √(−2 ln 0.1) σ
//!   for Σ = σ² I, the Rayleigh / χ²₂ quantile);
//! - σ_W = √var(W);
//! - σ of θ' linearised about the predicted axis for the day's Sun direction
//!   (σ² = gᵀ Σ g, g the gradient of acos(k̂·ŝ) along east and north);
//! - the probability that θ' lies outside the satellite's band [θ'_min, θ'_max] for θ'
//!   Gaussian with the predicted mean and that σ: Φ((θ'_min − θ')/σ) + Φ((θ' − θ'_max)/σ),
//!   an edge at or beyond θ''s own range [0°, 180°] contributing no tail;
//! - the cone at most 180°, the whole sphere.
//!
//! The formulas themselves are those of [`crate::estimate::filter::uncertainty`].

use crate::estimate::filter::uncertainty::{
    cone_half_angle_rad, probability_outside_band, sun_aspect_sigma_rad, w_sigma_rpm,
};
use crate::model::StateUncertainty;
use nalgebra::Vector3;

/// Probability held by the reported cone about the predicted axis (90 %).
pub const CONE_PROBABILITY: f64 = 0.9;

/// The uncertainty figures of one predicted row (edge units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowUncertainty {
    /// Half-angle of the cone about the predicted axis holding 90 % of the axis error (deg).
    pub axis_cone_90_deg: f64,
    /// σ of W (rpm).
    pub w_sigma_rpm: f64,
    /// σ of θ' (deg), linearised from the axis covariance and the Sun direction.
    pub sun_aspect_sigma_deg: f64,
    /// Probability (0…1) that θ' lies outside the satellite's band that day.
    pub sun_aspect_out_of_band_probability: f64,
    /// Axis covariance in the tangent plane (east, north; rad²), as the model gave it.
    pub axis_cov_rad2: [[f64; 2]; 2],
}

/// The uncertainty figures of a predicted state with uncertainty `u`, axis (α, δ) (rad),
/// solar aspect θ' of that axis (rad), the Sun's unit vector `sun_unit` (equatorial frame
/// of date) and the satellite's band [`band_min_rad`, `band_max_rad`] of θ'.
pub fn row_uncertainty(
    u: &StateUncertainty,
    alpha_rad: f64,
    delta_rad: f64,
    sun_aspect_rad: f64,
    sun_unit: &Vector3<f64>,
    band_min_rad: f64,
    band_max_rad: f64,
) -> RowUncertainty {
    let cov = u.axis_cov_rad2;
    let sigma_t = sun_aspect_sigma_rad(alpha_rad, delta_rad, sun_unit, &cov);
    RowUncertainty {
        axis_cone_90_deg: cone_half_angle_rad(&cov, CONE_PROBABILITY).to_degrees(),
        w_sigma_rpm: w_sigma_rpm(u.w_var_rpm2),
        sun_aspect_sigma_deg: sigma_t.to_degrees(),
        sun_aspect_out_of_band_probability: probability_outside_band(
            sun_aspect_rad,
            sigma_t,
            band_min_rad,
            band_max_rad,
        ),
        axis_cov_rad2: cov,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::frames::unit_vector_from_ra_dec;
    use proptest::prelude::*;

    /// Agreement with a closed form evaluated independently (relative).
    const CLOSED_FORM_TOL_REL: f64 = 1e-7;
    /// Agreement of a probability with a tabulated normal value (absolute).
    const PROBABILITY_TOL: f64 = 1e-6;

    fn deg(x: f64) -> f64 {
        x.to_radians()
    }

    /// A geometry where east points at the Sun: axis at α = 0°, δ = 0°, Sun at α = 90°,
    /// δ = 0°, so θ' = 90° and dθ'/d(east) = −1, dθ'/d(north) = 0.
    fn east_sun() -> (f64, f64, Vector3<f64>) {
        (0.0, 0.0, unit_vector_from_ra_dec(deg(90.0), 0.0))
    }

    #[test]
    fn val_isotropic_cone_is_the_rayleigh_90_percent_quantile() {
        // Closed form (χ²₂ / Rayleigh): for Σ = σ² I the 90 % radius is √(−2 ln 0.1) σ
        // = 2.145966 σ (Papoulis, Probability, Random Variables and Stochastic
        // Processes, the Rayleigh distribution function 1 − exp(−r²/2σ²)).
        let sigma_deg = 0.05;
        let s = deg(sigma_deg);
        let (a, d, sun) = east_sun();
        let u = StateUncertainty {
            axis_cov_rad2: [[s * s, 0.0], [0.0, s * s]],
            w_var_rpm2: 0.0004,
        };
        let r = row_uncertainty(&u, a, d, deg(90.0), &sun, deg(60.0), deg(100.0));
        let expect = (-2.0 * 0.1_f64.ln()).sqrt() * sigma_deg;
        assert!(
            (r.axis_cone_90_deg - expect).abs() < CLOSED_FORM_TOL_REL * expect,
            "{} vs {expect}",
            r.axis_cone_90_deg
        );
        assert!((expect / sigma_deg - 2.145_966).abs() < 1e-6);
        assert!((r.w_sigma_rpm - 0.02).abs() < 1e-12);
    }

    #[test]
    fn val_sun_aspect_sigma_is_the_east_sigma_when_east_points_at_the_sun() {
        // With east pointing at the Sun, θ' = 90° − (east error) to first order, so
        // σ_θ' = √Σ_ee whatever Σ_nn.
        let (a, d, sun) = east_sun();
        let (se, sn) = (deg(0.3), deg(0.1));
        let u = StateUncertainty {
            axis_cov_rad2: [[se * se, 0.0], [0.0, sn * sn]],
            w_var_rpm2: 0.0,
        };
        let r = row_uncertainty(&u, a, d, deg(90.0), &sun, deg(60.0), deg(100.0));
        assert!((r.sun_aspect_sigma_deg - 0.3).abs() < CLOSED_FORM_TOL_REL * 0.3);
    }

    #[test]
    fn val_band_probability_is_the_normal_tail() {
        // θ' = 90° with σ_θ' = 1°, band [60°, 91.644854°]: the upper edge is 1.644854 σ
        // away, the lower 30 σ, so P(outside) = 1 − Φ(1.644854) = 0.05 (Abramowitz &
        // Stegun 1964, Table 26.1).
        let (a, d, sun) = east_sun();
        let s = deg(1.0);
        let u = StateUncertainty {
            axis_cov_rad2: [[s * s, 0.0], [0.0, s * s]],
            w_var_rpm2: 0.0,
        };
        let r = row_uncertainty(&u, a, d, deg(90.0), &sun, deg(60.0), deg(91.644_853_627));
        assert!(
            (r.sun_aspect_out_of_band_probability - 0.05).abs() < PROBABILITY_TOL,
            "{}",
            r.sun_aspect_out_of_band_probability
        );
        // Both edges 1 σ away (band [89°, 91°]): 2 (1 − Φ(1)) = 0.317310508.
        let r = row_uncertainty(&u, a, d, deg(90.0), &sun, deg(89.0), deg(91.0));
        assert!((r.sun_aspect_out_of_band_probability - 0.317_310_508).abs() < PROBABILITY_TOL);
    }

    #[test]
    fn a_band_edge_at_the_end_of_the_sun_aspects_range_has_no_tail() {
        // θ' = 90° with σ_θ' = 60°: a band [0°, 180°] holds every θ', so it is never left.
        // θ' = 10° with σ_θ' = 10° in [0°, 26.448536°]: left only above, 1 − Φ(1.644854) =
        // 0.05 (Abramowitz & Stegun 1964, Table 26.1); counting a tail below 0° would add
        // Φ(−1) = 0.159.
        let (a, d, sun) = east_sun();
        let wide = |s_deg: f64| StateUncertainty {
            axis_cov_rad2: [[deg(s_deg).powi(2), 0.0], [0.0, deg(s_deg).powi(2)]],
            w_var_rpm2: 0.0,
        };
        let r = row_uncertainty(&wide(60.0), a, d, deg(90.0), &sun, 0.0, deg(180.0));
        assert_eq!(r.sun_aspect_out_of_band_probability, 0.0);
        let r = row_uncertainty(&wide(10.0), a, d, deg(10.0), &sun, 0.0, deg(26.448_536_27));
        assert!((r.sun_aspect_out_of_band_probability - 0.05).abs() < PROBABILITY_TOL);
        let r = row_uncertainty(&wide(60.0), a, d, deg(90.0), &sun, deg(60.0), deg(100.0));
        assert!(r.sun_aspect_out_of_band_probability > 0.5);
    }

    #[test]
    fn the_cone_is_at_most_the_whole_sphere() {
        // σ = 100° per axis: the flat-plane 90 % radius would be 215°.
        let (a, d, sun) = east_sun();
        let s = deg(100.0);
        let u = StateUncertainty {
            axis_cov_rad2: [[s * s, 0.0], [0.0, s * s]],
            w_var_rpm2: 0.0,
        };
        let r = row_uncertainty(&u, a, d, deg(90.0), &sun, deg(60.0), deg(100.0));
        assert_eq!(r.axis_cone_90_deg, 180.0);
    }

    proptest! {
        #[test]
        fn probability_is_a_probability_and_grows_with_sigma_inside_the_band(
            sigma_deg in 0.001_f64..20.0,
            factor in 1.0_f64..10.0,
            mean_deg in 61.0_f64..99.0,
            ratio in 0.01_f64..1.0,
        ) {
            let (a, d, sun) = east_sun();
            let cov = |s: f64| {
                let s = deg(s);
                StateUncertainty { axis_cov_rad2: [[s * s, 0.0], [0.0, ratio * s * s]], w_var_rpm2: s }
            };
            let lo = row_uncertainty(&cov(sigma_deg), a, d, deg(mean_deg), &sun, deg(60.0), deg(100.0));
            let hi = row_uncertainty(&cov(sigma_deg * factor), a, d, deg(mean_deg), &sun, deg(60.0), deg(100.0));
            for r in [lo, hi] {
                prop_assert!((0.0..=1.0).contains(&r.sun_aspect_out_of_band_probability));
                prop_assert!(r.axis_cone_90_deg >= 0.0 && r.w_sigma_rpm >= 0.0);
            }
            // A wider distribution with its mean inside the band leaves it more often,
            // and its cone and σ are no smaller.
            prop_assert!(hi.sun_aspect_out_of_band_probability >= lo.sun_aspect_out_of_band_probability - 1e-12);
            prop_assert!(hi.axis_cone_90_deg >= lo.axis_cone_90_deg * (1.0 - 1e-9));
            prop_assert!(hi.sun_aspect_sigma_deg >= lo.sun_aspect_sigma_deg * (1.0 - 1e-9));
            prop_assert!(hi.w_sigma_rpm >= lo.w_sigma_rpm);
        }
    }
}
