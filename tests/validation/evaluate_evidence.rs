//! Evidence for the `combined` target that is not met (SCD2 no-update over 12–23 February
//! 2002, θ ≤ 0.15° on day 11): the model *form* can follow that arc, but only with
//! parameters that differ, by many standard errors, from anything the records before the
//! arc determine. These are diagnostics, not predictions: the "hindsight" fit sees the
//! scored days on purpose and is never used to predict (see docs/torques-estimation.md).

use crate::support::dates::date;
use chrono::NaiveDate;
use spinaxis::estimate::{
    Estimate, FitConfig, History, SatelliteModel, TorqueParameters, fit, record_state,
};
use spinaxis::physics::frames::{angle_between_rad, unit_vector_from_ra_dec};
use spinaxis::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};

struct Setup {
    model: SatelliteModel,
    recs: Vec<spinaxis::domain::DailyRecord>,
}

fn setup() -> Setup {
    let sat = spinaxis::bundled::satellite("SCD2").unwrap();
    let model =
        SatelliteModel::from_satellite(&sat, IgrfModel::bundled().unwrap(), IGRF_MAX_DEGREE)
            .unwrap();
    Setup {
        model,
        recs: spinaxis::bundled::records("SCD2").unwrap(),
    }
}

/// θ (deg) on each day 13–23 February of the arc propagated from the 12 February record.
fn arc_errors(s: &Setup, p: &TorqueParameters) -> Vec<f64> {
    let start = s
        .recs
        .iter()
        .find(|r| r.date == date("2002-02-12"))
        .unwrap();
    let scored: Vec<_> = s
        .recs
        .iter()
        .filter(|r| r.date > start.date && r.date <= date("2002-02-23"))
        .collect();
    let dates: Vec<NaiveDate> = scored.iter().map(|r| r.date).collect();
    let states = s
        .model
        .predict(p, start.date, record_state(start), &dates)
        .unwrap();
    states
        .iter()
        .zip(&scored)
        .map(|(st, r)| {
            let rec = unit_vector_from_ra_dec(r.alpha_deg.to_radians(), r.delta_deg.to_radians());
            angle_between_rad(&st.spin_axis_equatorial(), &rec).to_degrees()
        })
        .collect()
}

fn estimate<'a>(e: &'a [Estimate], name: &str) -> &'a Estimate {
    e.iter().find(|e| e.name == name).unwrap()
}

#[test]
fn regress_scd2_12_to_23_february_needs_parameters_no_earlier_record_determines() {
    // Standard errors between the dipole fitted before the arc and on the arc itself.
    const MIN_SEPARATION_SIGMA: f64 = 3.0;
    // The no-update target of the arc's day 11.
    const DAY11_POINTING_TARGET_DEG: f64 = 0.15;
    // Band of the pinned day-11 pointing errors.
    const PINNED_TOL_DEG: f64 = 0.03;
    let s = setup();
    for srp in [false, true] {
        let config = FitConfig {
            solar_radiation: srp,
            ..FitConfig::default()
        };
        // Honest: the records before the arc's first scored day (1–12 February).
        let before = fit(
            &s.model,
            &History::strictly_before(&s.recs, date("2002-02-13")),
            &config,
            &spinaxis::work::Work::new(),
        )
        .unwrap();
        // Hindsight (diagnostic only): the arc's own 11 record pairs, 13–23 February.
        let own = fit(
            &s.model,
            &History::strictly_before(&s.recs, date("2002-02-24")),
            &FitConfig {
                window_days: 11,
                ..config
            },
            &spinaxis::work::Work::new(),
        )
        .unwrap();
        assert_eq!(own.first_date, date("2002-02-12"));
        let e_before = arc_errors(&s, &before.parameters);
        let e_own = arc_errors(&s, &own.parameters);
        let (mb, mo) = (
            estimate(&before.estimates, "dipole_z_a_m2"),
            estimate(&own.estimates, "dipole_z_a_m2"),
        );
        let sigma = (mb.standard_error.powi(2) + mo.standard_error.powi(2)).sqrt();
        let apart = (mb.value - mo.value).abs() / sigma;
        let report = format!(
            "srp={srp}: before m_z {:.4} ± {:.4}, own {:.4} ± {:.4} ({apart:.1} σ apart); day-11 θ before {:.3}°, own {:.3}°",
            mb.value, mb.standard_error, mo.value, mo.standard_error, e_before[10], e_own[10]
        );
        // The residual dipole of the arc differs from the one determined before it by more
        // than 3 σ (measured 6.3 σ without and 4.9 σ with the solar-radiation torque)...
        assert!(apart > MIN_SEPARATION_SIGMA, "{report}");
        // ...and even the arc's own parameters leave day 11 above the 0.15° target
        // (measured 0.586° and 0.188°): the 1-day residuals the fit leaves
        // (0.06° and 0.04° rms) accumulate along the arc.
        assert!(e_own[10] > DAY11_POINTING_TARGET_DEG, "{report}");
        // Pinned (±0.03°): the honest predictions of this arc, 0.723° (default model) and
        // 0.486° (with the solar-radiation torque fitted).
        let (pin_before, pin_own) = if srp { (0.486, 0.188) } else { (0.723, 0.586) };
        assert!(
            (e_before[10] - pin_before).abs() < PINNED_TOL_DEG,
            "{report}"
        );
        assert!((e_own[10] - pin_own).abs() < PINNED_TOL_DEG, "{report}");
    }
}
