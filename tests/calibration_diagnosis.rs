//! Which forecasts (`--mode forecast --horizon-days 7`, every prediction from
//! `History::strictly_before` its first scored day) fall outside the filter's 90 % regions
//! at leads 5–7, by how much, and what the calibration had learned from: for each such day
//! the variance that would have put the record on the region's edge (as σ) against the
//! variance added, and the number of past forecast errors at that lead.
//!
//! `cargo test --release --test calibration_diagnosis -- --ignored --nocapture`

use spinaxis::estimate::filter::calibration::{AxisErrorSample, SpinRateErrorSample};
use spinaxis::estimate::filter::{FilterPredictor, axis_offset_rad};
use spinaxis::estimate::{History, SatelliteModel};
use spinaxis::evaluate::tasks;
use spinaxis::physics::igrf::{IGRF_MAX_DEGREE, IgrfModel};
use spinaxis::predict::Mode;
use spinaxis::units::rpm_from_rad_s;

/// Shortest lead listed (days).
const FIRST_LEAD_LISTED_DAYS: i64 = 5;

#[test]
#[ignore = "release build: a minute; prints the forecasts outside their 90 % regions"]
fn forecasts_outside_their_90_percent_regions() {
    for name in ["SCD1", "SCD2"] {
        let sat = spinaxis::bundled::satellite(name).expect("bundled satellite");
        let records = spinaxis::bundled::records(name).expect("bundled records");
        let model = SatelliteModel::from_satellite(
            &sat,
            IgrfModel::bundled().expect("IGRF"),
            IGRF_MAX_DEGREE,
        )
        .expect("model");
        let filter = FilterPredictor::new(model);
        let work = spinaxis::work::Work::new();
        let (from, to) = (records[0].date, records[records.len() - 1].date);
        println!(
            "{name}: start → day, lead: axis θ, σ of P, σ needed / σ added; W error, σ needed / added (rpm); past errors at the lead"
        );
        for (start, scored) in tasks(&records, Mode::Forecast, 7, from, to) {
            let history = History::strictly_before(&records, records[scored[0]].date);
            let dates: Vec<_> = scored.iter().map(|&i| records[i].date).collect();
            let p = filter.forecast(&history, &dates, &work).expect("forecast");
            let past = filter
                .past_forecast_errors(&history, &work)
                .expect("past errors");
            for (s, &i) in p.states.iter().zip(&scored) {
                let rec = &records[i];
                let lead = (rec.date - records[start].date).num_days();
                if lead < FIRST_LEAD_LISTED_DAYS {
                    continue;
                }
                let r = filter.record_noise(p.selection.hyperparameters, s.delta_rad);
                let (va, vw) = (
                    p.selection.calibration.axis.at(lead),
                    p.selection.calibration.spin_rate.at(lead),
                );
                let mut pc = s.axis_cov_rad2;
                pc[0][0] -= va;
                pc[1][1] -= va;
                let a = AxisErrorSample {
                    lead_days: lead,
                    target_date: rec.date,
                    error_rad: axis_offset_rad(s.alpha_rad, s.delta_rad, rec),
                    predicted_cov_rad2: pc,
                    record_cov_rad2: [[r[(0, 0)], r[(0, 1)]], [r[(1, 0)], r[(1, 1)]]],
                };
                let w = SpinRateErrorSample {
                    lead_days: lead,
                    target_date: rec.date,
                    error_rpm: rec.w_rpm - rpm_from_rad_s(s.w_rad_s),
                    predicted_var_rpm2: s.w_var_rpm2 - vw,
                    record_var_rpm2: rpm_from_rad_s(rpm_from_rad_s(r[(2, 2)])),
                };
                let (need_a, need_w) = (a.added_variance(), w.added_variance());
                if need_a <= va && need_w <= vw {
                    continue;
                }
                let at_lead = past.axis.iter().filter(|x| x.lead_days == lead).count();
                println!(
                    "  {} → {} L{lead}: axis {} θ {:.3}°, σP {:.3}°, {:.3}° / {:.3}°; W {} {:+.3}, {:.3} / {:.3}; {at_lead} of {}",
                    records[start].date,
                    rec.date,
                    if need_a > va { "OUT" } else { "in" },
                    a.error_rad[0].hypot(a.error_rad[1]).to_degrees(),
                    (0.5 * (pc[0][0] + pc[1][1])).sqrt().to_degrees(),
                    need_a.sqrt().to_degrees(),
                    va.sqrt().to_degrees(),
                    if need_w > vw { "OUT" } else { "in" },
                    w.error_rpm,
                    need_w.sqrt(),
                    vw.sqrt(),
                    past.axis.len()
                );
            }
        }
    }
}
