//! The sequential estimator's passes kept between processes (`filter_passes`, migration
//! 0006): per satellite, every hyperparameter candidate's state after every record it has
//! processed, with those records, so that a nightly job in a new process extends the
//! passes by its new records ([`crate::estimate::filter::FilterPredictor::restore`]).
//!
//! A row is used only under its `fingerprint` (everything the passes are computed from
//! besides the records, [`crate::estimate::filter::FilterPredictor::fingerprint`] hashed
//! with this encoding's version); the records stored with it are compared with each
//! history record by record, and the restore recomputes sample states bit for bit, so a
//! stale pass is never used.
//!
//! **Encoding** (little-endian, every f64 by its bits so that a pass comes back exactly):
//! `u32` record count n, `u32` candidate count c; n records (date as `i32` days from
//! 0001-01-01 (CE day number), α, δ, W as f64, flags `u8` (bit 0 manoeuvre, bit 1 θ'
//! present, bit 2 elements present), θ' f64 if present, six element f64 if present);
//! then c × n states (date `i32`, α, δ, W, six parameters, the 45 upper-triangle entries
//! of the 9 × 9 covariance row by row, the log-likelihood as f64, scored updates `u32`,
//! `u32` count k of pre-manoeuvre parameter triples and 3k f64, `u32` count r of restarts
//! after a failure, each its date `i32` and its reason as text); then, per candidate, a
//! `u32` count m ≤ n of forecast entries, each a `u8` (1: present) followed, if present,
//! by a `u32` day count and that many forecast states (date `i32`, α, δ, W, the 2 × 2
//! axis covariance row by row, the W variance, as f64), the filter state on the last day
//! (encoded as the pass states) and a `u8` (1: the forecast was cut) followed, if cut, by
//! the first day not predicted `i32` and the reason as text; then, per candidate, a
//! `u32` count m ≤ n of
//! calibration entries, each a `u8` (1: present) followed, if present, by the axis and
//! then the W lead variances, each a `u32` count, that many f64 and the `u32` sample
//! count. Text is a `u32` byte count and that many bytes of UTF-8.

use chrono::{Datelike, NaiveDate};
use sha2::{Digest, Sha256};

use super::{Store, StoreError, StoreResult, satellite_id};
use crate::domain::{DailyRecord, OrbitalElementsDeg};
use crate::estimate::filter::calibration::{CovarianceCalibration, LeadVariances};
use crate::estimate::filter::predictor::{ForecastCut, KeptForecast, PassSnapshot};
use crate::estimate::filter::{
    FilterState, ForecastState, PassRestart, STATE_DIM, StateCovariance,
};
use crate::physics::torques::SpinState;

/// Version of the encoding and of the pass bookkeeping; part of the fingerprint, so that a
/// row written by another version is never decoded as this one.
pub const FILTER_PASSES_FORMAT: u32 = 4;

/// The stored fingerprint of a filter's passes: SHA-256 (hex) of the encoding version and
/// the filter's own fingerprint.
pub fn passes_fingerprint(filter_fingerprint: &str) -> String {
    let mut h = Sha256::new();
    h.update(FILTER_PASSES_FORMAT.to_le_bytes());
    h.update(filter_fingerprint.as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

impl Store {
    /// The passes stored for `satellite` under `fingerprint` (from [`passes_fingerprint`]),
    /// if any. A row of another fingerprint is ignored.
    pub async fn load_filter_passes(
        &self,
        satellite: &str,
        fingerprint: &str,
    ) -> StoreResult<Option<PassSnapshot>> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let row: Option<Vec<u8>> = sqlx::query_scalar(
            "SELECT passes FROM filter_passes WHERE satellite_id = ? AND fingerprint = ?",
        )
        .bind(sat)
        .bind(fingerprint.to_owned())
        .fetch_optional(&self.pool)
        .await?;
        row.map(|b| decode(&b)).transpose()
    }

    /// Stores `passes` for `satellite` under `fingerprint`, replacing what was stored.
    pub async fn save_filter_passes(
        &self,
        satellite: &str,
        fingerprint: &str,
        passes: &PassSnapshot,
    ) -> StoreResult<()> {
        let sat = satellite_id(&self.pool, satellite).await?;
        let blob = encode(passes);
        let _write = self.write_permit().await?;
        sqlx::query(
            "INSERT INTO filter_passes (satellite_id, fingerprint, record_count, candidates, passes) \
             VALUES (?, ?, ?, ?, ?) \
             ON CONFLICT (satellite_id) DO UPDATE SET fingerprint = excluded.fingerprint, \
             record_count = excluded.record_count, candidates = excluded.candidates, \
             passes = excluded.passes, \
             updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')",
        )
        .bind(sat)
        .bind(fingerprint.to_owned())
        .bind(passes.records.len() as i64)
        .bind(passes.states.len() as i64)
        .bind(blob)
        .execute(&self.pool)
        .await?;
        Ok(())
    }
}

fn put_f64(out: &mut Vec<u8>, x: f64) {
    out.extend_from_slice(&x.to_bits().to_le_bytes());
}

fn put_u32(out: &mut Vec<u8>, x: u32) {
    out.extend_from_slice(&x.to_le_bytes());
}

fn put_date(out: &mut Vec<u8>, d: NaiveDate) {
    out.extend_from_slice(&d.num_days_from_ce().to_le_bytes());
}

fn put_text(out: &mut Vec<u8>, text: &str) {
    put_u32(out, len_u32(text.len()));
    out.extend_from_slice(text.as_bytes());
}

fn len_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

fn put_state(out: &mut Vec<u8>, s: &FilterState) {
    put_date(out, s.date);
    put_f64(out, s.spin.alpha_rad);
    put_f64(out, s.spin.delta_rad);
    put_f64(out, s.spin.spin_rate_rad_s);
    for p in s.parameters {
        put_f64(out, p);
    }
    for i in 0..STATE_DIM {
        for j in i..STATE_DIM {
            put_f64(out, s.covariance[(i, j)]);
        }
    }
    put_f64(out, s.log_likelihood);
    put_u32(out, len_u32(s.scored_updates));
    put_u32(out, len_u32(s.pre_manoeuvre_parameters.len()));
    for p in &s.pre_manoeuvre_parameters {
        for x in p {
            put_f64(out, *x);
        }
    }
    put_u32(out, len_u32(s.restarts.len()));
    for r in &s.restarts {
        put_date(out, r.date);
        put_text(out, &r.reason);
    }
}

/// The binary encoding of `passes` (module notes).
pub fn encode(passes: &PassSnapshot) -> Vec<u8> {
    let n = passes.records.len();
    let per_state = 4 + 8 * (9 + STATE_DIM * (STATE_DIM + 1) / 2 + 1) + 8;
    let mut out = Vec::with_capacity(8 + n * 90 + passes.states.len() * n * per_state);
    put_u32(&mut out, len_u32(n));
    put_u32(&mut out, len_u32(passes.states.len()));
    for r in &passes.records {
        put_date(&mut out, r.date);
        put_f64(&mut out, r.alpha_deg);
        put_f64(&mut out, r.delta_deg);
        put_f64(&mut out, r.w_rpm);
        let flags = u8::from(r.attitude_manoeuvre)
            | (u8::from(r.sun_aspect_deg.is_some()) << 1)
            | (u8::from(r.elements.is_some()) << 2);
        out.push(flags);
        if let Some(s) = r.sun_aspect_deg {
            put_f64(&mut out, s);
        }
        if let Some(e) = &r.elements {
            for x in [
                e.a_m,
                e.e,
                e.i_deg,
                e.raan_deg,
                e.argp_deg,
                e.mean_anomaly_deg,
            ] {
                put_f64(&mut out, x);
            }
        }
    }
    for states in &passes.states {
        for s in states {
            put_state(&mut out, s);
        }
    }
    for forecasts in &passes.forecasts {
        put_u32(&mut out, len_u32(forecasts.len()));
        for f in forecasts {
            match f {
                None => out.push(0),
                Some(kept) => {
                    out.push(1);
                    put_u32(&mut out, len_u32(kept.days.len()));
                    for s in &kept.days {
                        put_date(&mut out, s.date);
                        for x in [
                            s.alpha_rad,
                            s.delta_rad,
                            s.w_rad_s,
                            s.axis_cov_rad2[0][0],
                            s.axis_cov_rad2[0][1],
                            s.axis_cov_rad2[1][0],
                            s.axis_cov_rad2[1][1],
                            s.w_var_rpm2,
                        ] {
                            put_f64(&mut out, x);
                        }
                    }
                    put_state(&mut out, &kept.end);
                    match &kept.cut {
                        None => out.push(0),
                        Some(cut) => {
                            out.push(1);
                            put_date(&mut out, cut.date);
                            put_text(&mut out, &cut.reason);
                        }
                    }
                }
            }
        }
    }
    for calibrations in &passes.calibrations {
        put_u32(&mut out, len_u32(calibrations.len()));
        for k in calibrations {
            match k {
                None => out.push(0),
                Some(k) => {
                    out.push(1);
                    for v in [&k.axis, &k.spin_rate] {
                        put_u32(&mut out, len_u32(v.by_lead.len()));
                        for x in &v.by_lead {
                            put_f64(&mut out, *x);
                        }
                        put_u32(&mut out, len_u32(v.samples));
                    }
                }
            }
        }
    }
    out
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> StoreResult<[u8; N]> {
        let end = self.at.checked_add(N).filter(|e| *e <= self.bytes.len());
        let Some(end) = end else {
            return Err(StoreError::Corrupt("filter passes: truncated".into()));
        };
        let mut a = [0u8; N];
        a.copy_from_slice(&self.bytes[self.at..end]);
        self.at = end;
        Ok(a)
    }

    fn f64(&mut self) -> StoreResult<f64> {
        Ok(f64::from_bits(u64::from_le_bytes(self.take::<8>()?)))
    }

    fn u32(&mut self) -> StoreResult<u32> {
        Ok(u32::from_le_bytes(self.take::<4>()?))
    }

    fn u8(&mut self) -> StoreResult<u8> {
        Ok(self.take::<1>()?[0])
    }

    fn date(&mut self) -> StoreResult<NaiveDate> {
        let d = i32::from_le_bytes(self.take::<4>()?);
        NaiveDate::from_num_days_from_ce_opt(d)
            .ok_or_else(|| StoreError::Corrupt(format!("filter passes: day number {d}")))
    }

    fn state(&mut self) -> StoreResult<FilterState> {
        let date = self.date()?;
        let spin = SpinState {
            alpha_rad: self.f64()?,
            delta_rad: self.f64()?,
            spin_rate_rad_s: self.f64()?,
        };
        let mut parameters = [0.0; 6];
        for p in &mut parameters {
            *p = self.f64()?;
        }
        let mut covariance = StateCovariance::zeros();
        for i in 0..STATE_DIM {
            for j in i..STATE_DIM {
                let v = self.f64()?;
                covariance[(i, j)] = v;
                covariance[(j, i)] = v;
            }
        }
        let log_likelihood = self.f64()?;
        let scored_updates = self.u32()? as usize;
        let k = self.count(24)?;
        let mut pre_manoeuvre_parameters = Vec::with_capacity(k);
        for _ in 0..k {
            pre_manoeuvre_parameters.push([self.f64()?, self.f64()?, self.f64()?]);
        }
        let k = self.count(8)?;
        let mut restarts = Vec::with_capacity(k);
        for _ in 0..k {
            restarts.push(PassRestart {
                date: self.date()?,
                reason: self.text()?,
            });
        }
        Ok(FilterState {
            date,
            spin,
            parameters,
            covariance,
            log_likelihood,
            scored_updates,
            pre_manoeuvre_parameters,
            restarts,
        })
    }

    fn text(&mut self) -> StoreResult<String> {
        let n = self.count(1)?;
        let bytes = self.bytes[self.at..self.at + n].to_vec();
        self.at += n;
        String::from_utf8(bytes)
            .map_err(|_| StoreError::Corrupt("filter passes: text not UTF-8".into()))
    }

    /// A count that must fit in what is left (each item at least `min_bytes`).
    /// Per candidate (`candidates` of them), a count of at most `records` entries, each a
    /// flag byte (0 none, 1 one entry read by `entry`): the kept forecasts' and
    /// calibrations' layout; `what` names them in a corrupt-data error.
    fn optional_entries<T>(
        &mut self,
        candidates: usize,
        records: usize,
        what: &str,
        mut entry: impl FnMut(&mut Self) -> StoreResult<T>,
    ) -> StoreResult<Vec<Vec<Option<T>>>> {
        let mut out = Vec::with_capacity(candidates);
        for _ in 0..candidates {
            let m = self.count(1)?;
            if m > records {
                return Err(StoreError::Corrupt(format!(
                    "filter passes: {m} {what} entries for {records} records"
                )));
            }
            let mut entries = Vec::with_capacity(m);
            for _ in 0..m {
                entries.push(match self.u8()? {
                    0 => None,
                    1 => Some(entry(self)?),
                    other => {
                        return Err(StoreError::Corrupt(format!(
                            "filter passes: {what} entry flag {other:#x}"
                        )));
                    }
                });
            }
            out.push(entries);
        }
        Ok(out)
    }

    fn count(&mut self, min_bytes: usize) -> StoreResult<usize> {
        let n = self.u32()? as usize;
        if n.saturating_mul(min_bytes) > self.bytes.len() - self.at {
            return Err(StoreError::Corrupt(format!(
                "filter passes: count {n} exceeds the data"
            )));
        }
        Ok(n)
    }
}

/// Decodes [`encode`]'s bytes.
pub fn decode(bytes: &[u8]) -> StoreResult<PassSnapshot> {
    let mut r = Reader { bytes, at: 0 };
    let n = r.count(29)?;
    let c = r.u32()? as usize;
    let mut records = Vec::with_capacity(n);
    for _ in 0..n {
        let date = r.date()?;
        let (alpha_deg, delta_deg, w_rpm) = (r.f64()?, r.f64()?, r.f64()?);
        let flags = r.u8()?;
        if flags & !0b111 != 0 {
            return Err(StoreError::Corrupt(format!(
                "filter passes: record flags {flags:#x}"
            )));
        }
        let sun_aspect_deg = if flags & 2 != 0 { Some(r.f64()?) } else { None };
        let elements = if flags & 4 != 0 {
            Some(OrbitalElementsDeg {
                a_m: r.f64()?,
                e: r.f64()?,
                i_deg: r.f64()?,
                raan_deg: r.f64()?,
                argp_deg: r.f64()?,
                mean_anomaly_deg: r.f64()?,
            })
        } else {
            None
        };
        records.push(DailyRecord {
            date,
            alpha_deg,
            delta_deg,
            w_rpm,
            sun_aspect_deg,
            elements,
            attitude_manoeuvre: flags & 1 != 0,
        });
    }
    if c.saturating_mul(n).saturating_mul(8) > bytes.len() - r.at {
        return Err(StoreError::Corrupt(format!(
            "filter passes: {c} candidates exceed the data"
        )));
    }
    let mut states = Vec::with_capacity(c);
    for _ in 0..c {
        let mut pass = Vec::with_capacity(n);
        for _ in 0..n {
            pass.push(r.state()?);
        }
        states.push(pass);
    }
    let forecasts = r.optional_entries(c, n, "forecast", |r| {
        let k = r.count(68)?;
        let mut days = Vec::with_capacity(k);
        for _ in 0..k {
            let date = r.date()?;
            let (alpha_rad, delta_rad, w_rad_s) = (r.f64()?, r.f64()?, r.f64()?);
            let axis_cov_rad2 = [[r.f64()?, r.f64()?], [r.f64()?, r.f64()?]];
            days.push(ForecastState {
                date,
                alpha_rad,
                delta_rad,
                w_rad_s,
                axis_cov_rad2,
                w_var_rpm2: r.f64()?,
            });
        }
        let end = r.state()?;
        let cut = match r.u8()? {
            0 => None,
            1 => Some(ForecastCut {
                date: r.date()?,
                reason: r.text()?,
            }),
            other => {
                return Err(StoreError::Corrupt(format!(
                    "filter passes: forecast cut flag {other:#x}"
                )));
            }
        };
        Ok(KeptForecast { days, end, cut })
    })?;
    let calibrations = r.optional_entries(c, n, "calibration", |r| {
        let mut lead_variances = || -> StoreResult<LeadVariances> {
            let k = r.count(8)?;
            let mut by_lead = Vec::with_capacity(k);
            for _ in 0..k {
                by_lead.push(r.f64()?);
            }
            Ok(LeadVariances {
                by_lead,
                samples: r.u32()? as usize,
            })
        };
        let axis = lead_variances()?;
        let spin_rate = lead_variances()?;
        Ok(CovarianceCalibration { axis, spin_rate })
    })?;
    if r.at != bytes.len() {
        return Err(StoreError::Corrupt(format!(
            "filter passes: {} bytes after the data",
            bytes.len() - r.at
        )));
    }
    Ok(PassSnapshot {
        records,
        states,
        forecasts,
        calibrations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::filter::FilterPredictor;
    use crate::estimate::filter::predictor::SnapshotRefusal;
    use crate::work::Work;

    use crate::estimate::filter::predictor::test_fixtures::{history, small_scd2_predictor};

    /// Two candidates, SCD2's first six records (the 02-05 manoeuvre among them).
    fn predictor() -> (FilterPredictor, Vec<DailyRecord>) {
        let (p, records) = small_scd2_predictor(6, &[0.03]);
        assert!(records.iter().skip(1).any(|r| r.attitude_manoeuvre));
        (p, records)
    }

    #[test]
    fn stored_passes_come_back_bit_for_bit_and_extend_as_in_one_process() {
        let (a, records) = predictor();
        let dates = [records[5].date + chrono::Duration::days(1)];
        let work = Work::new();
        a.forecast(&history(&records, 5), &dates[..0], &work)
            .unwrap();
        let snapshot = a.snapshot().unwrap();
        assert_eq!(snapshot.records.len(), 5);
        assert!(
            snapshot.forecasts.iter().flatten().any(Option::is_some),
            "the calibration's forecasts are kept with the passes"
        );
        assert!(
            snapshot.calibrations.iter().flatten().any(Option::is_some),
            "and the calibrations"
        );
        let decoded = decode(&encode(&snapshot)).unwrap();
        assert_eq!(decoded, snapshot);
        // A new process: restored, then extended by the sixth record.
        let (b, _) = predictor();
        b.restore(decoded).unwrap();
        let extended = b.forecast(&history(&records, 6), &dates, &work).unwrap();
        let in_one = a.forecast(&history(&records, 6), &dates, &work).unwrap();
        assert_eq!(extended, in_one);
        assert_eq!(b.snapshot(), a.snapshot());
        // Passes covering no more records than those kept are not taken up.
        assert_eq!(b.restore(snapshot), Err(SnapshotRefusal::NotLonger));
    }

    #[test]
    fn restarts_and_cut_forecasts_come_back_as_stored() {
        let (a, records) = predictor();
        a.forecast(&history(&records, 5), &[], &Work::new())
            .unwrap();
        let mut snapshot = a.snapshot().unwrap();
        snapshot.states[1][3].restarts.push(PassRestart {
            date: records[3].date,
            reason: "the day steps from 2002-02-03 to this record failed: ü".into(),
        });
        let kept = snapshot
            .forecasts
            .iter_mut()
            .flatten()
            .flatten()
            .next()
            .expect("a kept forecast");
        kept.days.truncate(2);
        kept.cut = Some(ForecastCut {
            date: kept.days[1].date + chrono::Duration::days(1),
            reason: "propagation: stopped".into(),
        });
        let decoded = decode(&encode(&snapshot)).unwrap();
        assert_eq!(decoded, snapshot);
    }

    #[test]
    fn passes_of_another_filter_are_refused() {
        let (a, records) = predictor();
        a.forecast(&history(&records, 6), &[], &Work::new())
            .unwrap();
        let good = a.snapshot().unwrap();
        // A state the filter would not compute (the last, as after a code change).
        let mut last = good.clone();
        last.states[1][5].covariance[(0, 0)] *= 1.0 + 1e-15;
        let (b, _) = predictor();
        assert_eq!(
            b.restore(last),
            Err(SnapshotRefusal::Recomputed {
                candidate: 1,
                record: 5
            })
        );
        // Another manoeuvre restart.
        let m = good
            .records
            .iter()
            .position(|r| r.attitude_manoeuvre)
            .unwrap();
        let mut restart = good.clone();
        restart.states[0][m].parameters[0] += 1e-12;
        assert!(matches!(
            b.restore(restart),
            Err(SnapshotRefusal::Recomputed { candidate: 0, .. })
        ));
        // A kept forecast the filter would not compute.
        let mut forecast = good.clone();
        let (c, i) = forecast
            .forecasts
            .iter()
            .enumerate()
            .find_map(|(c, f)| f.iter().position(Option::is_some).map(|i| (c, i)))
            .unwrap();
        if let Some(kept) = &mut forecast.forecasts[c][i] {
            kept.days[0].w_var_rpm2 *= 1.0 + 1e-15;
        }
        assert_eq!(
            b.restore(forecast),
            Err(SnapshotRefusal::RecomputedForecast {
                candidate: c,
                record: i
            })
        );
        // A kept calibration the filter would not compute (the last, as after a change of
        // the calibration's code).
        let mut calibration = good.clone();
        let (c, i) = calibration
            .calibrations
            .iter()
            .enumerate()
            .flat_map(|(c, k)| k.iter().enumerate().map(move |(i, x)| (c, i, x.is_some())))
            .filter(|x| x.2)
            .map(|(c, i, _)| (c, i))
            .next_back()
            .unwrap();
        if let Some(k) = &mut calibration.calibrations[c][i] {
            k.axis.samples += 1;
        }
        assert_eq!(
            b.restore(calibration),
            Err(SnapshotRefusal::RecomputedCalibration {
                candidate: c,
                record: i
            })
        );
        // Another grid.
        let mut shape = good.clone();
        shape.states.pop();
        assert_eq!(b.restore(shape), Err(SnapshotRefusal::Shape));
        // A truncated or padded blob is corrupt, never misread.
        let blob = encode(&good);
        assert!(decode(&blob[..blob.len() - 1]).is_err());
        let mut padded = blob.clone();
        padded.push(0);
        assert!(decode(&padded).is_err());
        b.restore(good).unwrap();
    }
}
