//! The CSV mirror of the nightly forecast, for operators' spreadsheets.
//!
//! One header row, then one row per forecast day:
//!
//! | column | meaning |
//! |---|---|
//! | `satellite` | satellite name |
//! | `date` | day of the prediction (epoch 00:00 UTC) |
//! | `epoch_utc` | the same epoch as the AEM writes it |
//! | `lead_days` | days after the last record the forecast starts from |
//! | `alpha_deg`, `delta_deg` | spin axis, mean equator and equinox of date (as everywhere in spinaxis) |
//! | `w_rpm` | spin rate |
//! | `sun_aspect_deg` | solar aspect angle θ' |
//! | `sun_aspect_out_of_band` | `true`/`false`: θ' outside the satellite's band |
//! | `alpha_eme2000_deg`, `delta_eme2000_deg` | the spin axis precessed to EME2000, as in the AEM |
//! | `spin_angle_vel_deg_s` | W in deg/s, as in the AEM |
//! | `axis_cone_90_deg` | half-angle of the cone about the predicted axis holding 90 % of its error (empty: the model gives no uncertainty) |
//! | `w_sigma_rpm` | σ of W (empty likewise) |
//! | `sun_aspect_sigma_deg` | σ of θ' (empty likewise) |
//! | `sun_aspect_out_of_band_probability` | probability (0–1) that θ' is outside the band that day (empty likewise) |

use super::aem::{DEG_S_PER_RPM, ccsds_epoch};
use super::{
    ForecastSample, ProductError, ProductMeta, printed_angle_0_360_deg, spin_axis_eme2000_deg,
    validate_samples,
};

/// The CSV header, in column order.
pub const CSV_HEADER: [&str; 16] = [
    "satellite",
    "date",
    "epoch_utc",
    "lead_days",
    "alpha_deg",
    "delta_deg",
    "w_rpm",
    "sun_aspect_deg",
    "sun_aspect_out_of_band",
    "alpha_eme2000_deg",
    "delta_eme2000_deg",
    "spin_angle_vel_deg_s",
    "axis_cone_90_deg",
    "w_sigma_rpm",
    "sun_aspect_sigma_deg",
    "sun_aspect_out_of_band_probability",
];

/// Writes the CSV product (header row + rows, `\n` line ends).
pub fn write_csv(meta: &ProductMeta, samples: &[ForecastSample]) -> Result<String, ProductError> {
    validate_samples(samples)?;
    let mut w = ::csv::WriterBuilder::new()
        .terminator(::csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.write_record(CSV_HEADER)
        .map_err(|e| ProductError::Csv(e.to_string()))?;
    for s in samples {
        let (a_j2000, d_j2000) = spin_axis_eme2000_deg(s);
        let u = s.uncertainty;
        let figure = |f: fn(&super::SampleUncertainty) -> f64| {
            u.as_ref()
                .map_or_else(String::new, |u| format!("{:.6}", f(u)))
        };
        let row = [
            meta.object_name.clone(),
            s.date.to_string(),
            ccsds_epoch(s.date),
            s.lead_days.to_string(),
            printed_angle_0_360_deg(s.alpha_deg),
            format!("{:.6}", s.delta_deg),
            format!("{:.6}", s.w_rpm),
            format!("{:.6}", s.sun_aspect_deg),
            s.sun_aspect_out_of_band.to_string(),
            printed_angle_0_360_deg(a_j2000),
            format!("{d_j2000:.6}"),
            format!("{:.6}", s.w_rpm * DEG_S_PER_RPM),
            figure(|u| u.axis_cone_90_deg),
            figure(|u| u.w_sigma_rpm),
            figure(|u| u.sun_aspect_sigma_deg),
            figure(|u| u.sun_aspect_out_of_band_probability),
        ];
        w.write_record(&row)
            .map_err(|e| ProductError::Csv(e.to_string()))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| ProductError::Csv(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| ProductError::Csv(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{meta, scd1_like_samples};
    use super::*;

    #[test]
    fn csv_round_trips_through_the_csv_reader() {
        let samples = scd1_like_samples();
        let text = write_csv(&meta(), &samples).unwrap();
        let mut r = ::csv::Reader::from_reader(text.as_bytes());
        let headers = r.headers().unwrap().clone();
        assert_eq!(headers.len(), CSV_HEADER.len());
        assert_eq!(&headers[4], "alpha_deg");
        let rows: Vec<::csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        assert_eq!(rows.len(), samples.len());
        for (row, s) in rows.iter().zip(&samples) {
            assert_eq!(&row[1], s.date.to_string());
            let alpha: f64 = row[4].parse().unwrap();
            assert!((alpha - s.alpha_deg).abs() < 1e-6);
            let w_deg_s: f64 = row[11].parse().unwrap();
            assert!((w_deg_s - 6.0 * s.w_rpm).abs() < 1e-6);
            assert_eq!(&row[8], "false");
            // a model without uncertainty leaves its columns empty
            assert!((12..16).all(|i| row[i].is_empty()), "{row:?}");
        }
    }

    /// A forecast with uncertainty (the `filter`'s) writes its 90 % cone, σ_W, σ_θ' and
    /// the probability of θ' outside the band in the last four columns, as the API's rows
    /// carry them.
    #[test]
    fn the_csv_carries_each_days_uncertainty_when_the_model_gives_one() {
        let mut samples = scd1_like_samples();
        for (k, s) in samples.iter_mut().enumerate() {
            s.uncertainty = Some(super::super::SampleUncertainty {
                axis_cone_90_deg: 0.2 * (k + 1) as f64,
                w_sigma_rpm: 0.01 * (k + 1) as f64,
                sun_aspect_sigma_deg: 0.1 * (k + 1) as f64,
                sun_aspect_out_of_band_probability: 0.05 * k as f64,
            });
        }
        let text = write_csv(&meta(), &samples).unwrap();
        let mut r = ::csv::Reader::from_reader(text.as_bytes());
        let headers = r.headers().unwrap().clone();
        assert_eq!(&headers[12], "axis_cone_90_deg");
        assert_eq!(&headers[15], "sun_aspect_out_of_band_probability");
        let rows: Vec<::csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
        assert_eq!(&rows[1][12], "0.400000");
        assert_eq!(&rows[1][13], "0.020000");
        assert_eq!(&rows[1][14], "0.200000");
        assert_eq!(&rows[2][15], "0.100000");
        // a probability outside [0, 1] is refused as any value out of range is
        samples[0]
            .uncertainty
            .as_mut()
            .unwrap()
            .sun_aspect_out_of_band_probability = 1.5;
        assert!(matches!(
            write_csv(&meta(), &samples),
            Err(ProductError::InvalidValue {
                field: "sun_aspect_out_of_band_probability",
                ..
            })
        ));
    }
}
