//! Run statistics: count, mean and sample standard deviation of each difference, and
//! the flagged-day counts.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};

/// Count, mean and sample standard deviation of one quantity over a run's rows.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Stats {
    /// Number of values.
    pub count: usize,
    /// Arithmetic mean (None when `count` = 0).
    pub mean: Option<f64>,
    /// Sample standard deviation, √(Σ(x − x̄)²/(n − 1)) (None when `count` < 2) — the
    /// estimator seed 001's Tables 4, 6, 8, 10, 13 and 14 use (ERRATA 17).
    pub std: Option<f64>,
}

impl Stats {
    /// Statistics of the given values (two-pass: mean first, then the squared deviations,
    /// which keeps full precision for the small spreads of these runs).
    pub fn of(values: &[f64]) -> Self {
        let count = values.len();
        if count == 0 {
            return Self::default();
        }
        let mean = values.iter().sum::<f64>() / count as f64;
        let std = (count >= 2).then(|| {
            (values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (count - 1) as f64).sqrt()
        });
        Self {
            count,
            mean: Some(mean),
            std,
        }
    }
}

/// How many days raised one flag, and the first of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FlagSummary {
    /// Number of rows (days) with the flag set.
    pub count: usize,
    /// Date of the first such row.
    pub first_date: Option<NaiveDate>,
}

impl FlagSummary {
    /// Counts a row with date `date` whose flag is `set`.
    pub fn add(&mut self, date: NaiveDate, set: bool) {
        if set {
            self.count += 1;
            if self.first_date.is_none_or(|d| date < d) {
                self.first_date = Some(date);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_standard_deviation() {
        // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, population std 2, sample std √(32/7).
        let s = Stats::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(s.count, 8);
        assert_eq!(s.mean, Some(5.0));
        assert!((s.std.unwrap() - (32.0_f64 / 7.0).sqrt()).abs() < 1e-15);
        assert_eq!(
            Stats::of(&[1.5]),
            Stats {
                count: 1,
                mean: Some(1.5),
                std: None
            }
        );
        assert_eq!(Stats::of(&[]), Stats::default());
    }

    #[test]
    fn flag_summary_keeps_the_earliest_date() {
        let d = |s: &str| s.parse::<NaiveDate>().unwrap();
        let mut f = FlagSummary::default();
        f.add(d("2002-02-03"), false);
        f.add(d("2002-02-04"), true);
        f.add(d("2002-02-02"), true);
        assert_eq!(
            f,
            FlagSummary {
                count: 2,
                first_date: Some(d("2002-02-02"))
            }
        );
    }
}
