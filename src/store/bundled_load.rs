//! The one-time load of the bundled satellites, records and space weather, and opening a
//! store with it (the server and `spinaxis nightly` open theirs so).

use super::records::write_record;
use super::satellites::insert_satellite_row;
use super::{DATE_FMT, SpaceWeatherDay, Store, StoreResult, satellite_id};
use crate::domain::{DailyRecord, Satellite};

/// Counts of what [`Store::load_bundled_once`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BundledLoad {
    /// Whether this call loaded the data (false: it had been loaded before).
    pub loaded: bool,
    /// Satellites inserted.
    pub satellites: u64,
    /// Records inserted.
    pub records: u64,
    /// Space-weather days inserted.
    pub space_weather_days: u64,
}

impl Store {
    /// Loads the bundled satellites, records and space weather once per database: the
    /// first call writes them (skipping any that already exist) and notes it in
    /// `app_meta`; later calls write nothing, so records an operator deleted stay deleted.
    pub async fn load_bundled_once(
        &self,
        satellites: &[(Satellite, Vec<DailyRecord>)],
        space_weather: &[SpaceWeatherDay],
        source: &str,
    ) -> StoreResult<BundledLoad> {
        let mut tx = self.pool.begin_with("BEGIN IMMEDIATE").await?;
        let done: Option<String> =
            sqlx::query_scalar("SELECT value FROM app_meta WHERE key = 'bundled_data_loaded_at'")
                .fetch_optional(&mut *tx)
                .await?;
        if done.is_some() {
            return Ok(BundledLoad::default());
        }
        let mut load = BundledLoad {
            loaded: true,
            ..BundledLoad::default()
        };
        for (sat, records) in satellites {
            let exists: Option<i64> =
                sqlx::query_scalar("SELECT id FROM satellites WHERE name = ?")
                    .bind(sat.name.clone())
                    .fetch_optional(&mut *tx)
                    .await?;
            let id = match exists {
                Some(id) => id,
                None => {
                    insert_satellite_row(&mut *tx, sat).await?;
                    load.satellites += 1;
                    satellite_id(&mut *tx, &sat.name).await?
                }
            };
            for r in records {
                let written = sqlx::query_scalar::<_, i64>(
                    "SELECT COUNT(*) FROM records WHERE satellite_id = ? AND date = ?",
                )
                .bind(id)
                .bind(r.date.format(DATE_FMT).to_string())
                .fetch_one(&mut *tx)
                .await?;
                if written == 0 {
                    write_record(&mut tx, id, r, source, false).await?;
                    load.records += 1;
                }
            }
        }
        for d in space_weather {
            let result = sqlx::query(
                "INSERT INTO space_weather (date, f107_sfu, f107_81d_sfu, kp, source) VALUES (?, ?, ?, ?, ?) \
                 ON CONFLICT (date) DO NOTHING",
            )
            .bind(d.date.format(DATE_FMT).to_string())
            .bind(d.f107_sfu)
            .bind(d.f107_81d_sfu)
            .bind(d.kp)
            .bind(source.to_owned())
            .execute(&mut *tx)
            .await?;
            load.space_weather_days += result.rows_affected();
        }
        sqlx::query(
            "INSERT INTO app_meta (key, value) VALUES ('bundled_data_loaded_at', strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))",
        )
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(load)
    }
}

/// Why [`Store::open_loading_bundled`] failed.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// Opening, migrating or writing the database failed.
    #[error(transparent)]
    Store(#[from] super::StoreError),
    /// The bundled data could not be parsed.
    #[error("{0}")]
    Bundled(String),
}

impl Store {
    /// Opens (creating and migrating) the database at `path` and, when `load_bundled`,
    /// loads the bundled SCD1/SCD2 satellites, records and space weather once per database
    /// (a second start adds nothing, and bundled records an operator deleted stay
    /// deleted). Space-weather spans are stored one row per day.
    pub async fn open_loading_bundled(
        path: &std::path::Path,
        load_bundled: bool,
    ) -> Result<Store, OpenError> {
        let store = Store::open(path).await?;
        if load_bundled {
            let bundled = |e: crate::bundled::DataError| OpenError::Bundled(e.to_string());
            let mut satellites = Vec::new();
            for sat in crate::bundled::satellites().map_err(bundled)? {
                let records = crate::bundled::records(&sat.name).map_err(bundled)?;
                satellites.push((sat, records));
            }
            let days =
                SpaceWeatherDay::each_day_of(&crate::bundled::space_weather().map_err(bundled)?);
            let load = store
                .load_bundled_once(&satellites, &days, "bundled")
                .await?;
            if load.loaded {
                tracing::info!(
                    satellites = load.satellites,
                    records = load.records,
                    space_weather_days = load.space_weather_days,
                    "loaded the bundled data (first start)"
                );
            }
        }
        Ok(store)
    }
}
