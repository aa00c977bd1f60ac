//! The `space_weather` table: the daily inputs of the TD88 density model.

use chrono::NaiveDate;
use serde::{Deserialize, Serialize};

use super::{DATE_FMT, Store, StoreResult, parse_date};

/// One day of space-weather inputs for the TD88 thermosphere model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpaceWeatherDay {
    /// The day (UTC).
    pub date: NaiveDate,
    /// Daily 10.7 cm solar flux F10.7 (solar flux units, 10⁻²² W m⁻² Hz⁻¹).
    pub f107_sfu: f64,
    /// 81-day centred mean of F10.7 (sfu).
    pub f107_81d_sfu: f64,
    /// Planetary geomagnetic index Kp (0–9).
    pub kp: f64,
}

impl SpaceWeatherDay {
    /// Every day of the periods, each with its period's values (the rows a period
    /// stores as): the one conversion from engine periods to stored days.
    pub fn each_day_of(periods: &[crate::domain::SpaceWeatherPeriod]) -> Vec<SpaceWeatherDay> {
        periods
            .iter()
            .flat_map(|p| {
                p.from
                    .iter_days()
                    .take_while(|d| *d <= p.to)
                    .map(|date| SpaceWeatherDay {
                        date,
                        f107_sfu: p.f107_sfu,
                        f107_81d_sfu: p.f107_81d_sfu,
                        kp: p.kp,
                    })
            })
            .collect()
    }
}

impl From<SpaceWeatherDay> for crate::domain::SpaceWeatherPeriod {
    /// The stored day as the one-day period the engine takes.
    fn from(d: SpaceWeatherDay) -> Self {
        crate::domain::SpaceWeatherPeriod {
            from: d.date,
            to: d.date,
            f107_sfu: d.f107_sfu,
            f107_81d_sfu: d.f107_81d_sfu,
            kp: d.kp,
        }
    }
}

/// A `space_weather` row.
#[derive(sqlx::FromRow)]
struct SpaceWeatherRow {
    date: String,
    f107_sfu: f64,
    f107_81d_sfu: f64,
    kp: f64,
}

impl SpaceWeatherRow {
    fn into_day(self) -> StoreResult<SpaceWeatherDay> {
        Ok(SpaceWeatherDay {
            date: parse_date(&self.date)?,
            f107_sfu: self.f107_sfu,
            f107_81d_sfu: self.f107_81d_sfu,
            kp: self.kp,
        })
    }
}

impl Store {
    /// Every stored space-weather day, by date.
    pub async fn list_space_weather(&self) -> StoreResult<Vec<SpaceWeatherDay>> {
        let rows: Vec<SpaceWeatherRow> = sqlx::query_as(
            "SELECT date, f107_sfu, f107_81d_sfu, kp FROM space_weather ORDER BY date",
        )
        .fetch_all(&self.pool)
        .await?;
        rows.into_iter().map(SpaceWeatherRow::into_day).collect()
    }

    /// Every stored space-weather day, by date, as the periods the density model reads.
    pub async fn space_weather_periods(
        &self,
    ) -> StoreResult<Vec<crate::domain::SpaceWeatherPeriod>> {
        Ok(self
            .list_space_weather()
            .await?
            .into_iter()
            .map(crate::domain::SpaceWeatherPeriod::from)
            .collect())
    }

    /// Inserts or replaces space-weather days in one transaction.
    pub async fn put_space_weather(
        &self,
        days: &[SpaceWeatherDay],
        source: &str,
    ) -> StoreResult<()> {
        let (_write, mut tx) = self.begin_write().await?;
        for d in days {
            upsert_space_weather(&mut tx, d, source).await?;
        }
        tx.commit().await?;
        Ok(())
    }
}

async fn upsert_space_weather(
    conn: &mut sqlx::SqliteConnection,
    d: &SpaceWeatherDay,
    source: &str,
) -> Result<(), sqlx::Error> {
    sqlx::query(
        "INSERT INTO space_weather (date, f107_sfu, f107_81d_sfu, kp, source) VALUES (?, ?, ?, ?, ?) \
         ON CONFLICT (date) DO UPDATE SET f107_sfu = excluded.f107_sfu, \
         f107_81d_sfu = excluded.f107_81d_sfu, kp = excluded.kp, source = excluded.source",
    )
    .bind(d.date.format(DATE_FMT).to_string())
    .bind(d.f107_sfu)
    .bind(d.f107_81d_sfu)
    .bind(d.kp)
    .bind(source.to_owned())
    .execute(conn)
    .await?;
    Ok(())
}

#[cfg(test)]
mod each_day_tests {
    use super::SpaceWeatherDay;
    use crate::domain::SpaceWeatherPeriod;
    use chrono::NaiveDate;

    #[test]
    fn each_day_of_a_period_is_one_stored_day_with_its_values() {
        let d = |s: &str| s.parse::<NaiveDate>().unwrap();
        let periods = [
            SpaceWeatherPeriod {
                from: d("2002-02-27"),
                to: d("2002-03-01"),
                f107_sfu: 205.0,
                f107_81d_sfu: 210.0,
                kp: 2.3,
            },
            SpaceWeatherPeriod {
                from: d("2002-03-02"),
                to: d("2002-03-02"),
                f107_sfu: 180.0,
                f107_81d_sfu: 200.0,
                kp: 2.0,
            },
        ];
        let days = SpaceWeatherDay::each_day_of(&periods);
        let dates: Vec<String> = days.iter().map(|x| x.date.to_string()).collect();
        assert_eq!(
            dates,
            ["2002-02-27", "2002-02-28", "2002-03-01", "2002-03-02"]
        );
        assert_eq!(days[2].f107_sfu, 205.0);
        assert_eq!(days[3].kp, 2.0);
        // Back to the engine: one one-day period per stored day, the same values.
        let back: Vec<SpaceWeatherPeriod> = days.iter().copied().map(Into::into).collect();
        assert!(back.iter().all(|p| p.from == p.to));
        assert_eq!(back[3].f107_81d_sfu, 200.0);
    }
}
