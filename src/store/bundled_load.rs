//! The one-time load of the bundled satellites, records and space weather, and opening a
//! store with it (the server and `spinaxis nightly` open theirs so).

use super::records::write_record;
use super::satellites::insert_satellite_row;
use super::{DATE_FMT, SpaceWeatherDay, Store, StoreResult, satellite_id};
use crate::domain::{DailyRecord, Satellite};

/// The `app_meta` key noting when the bundled data was loaded into the database.
const LOADED_KEY: &str = "bundled_data_loaded_at";
/// The `app_meta` key noting when the database was first opened without the bundled
/// data (`--no-bundled`, or satellites of its own already there): it never gets them.
const DECLINED_KEY: &str = "bundled_data_declined_at";

/// Counts of what [`Store::load_bundled_once`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BundledLoad {
    /// Whether this call loaded the data (false: it had been loaded before, or the
    /// database is one without it, [`BundledLoad::declined`]).
    pub loaded: bool,
    /// Whether the database is one without the bundled data: first opened with
    /// `--no-bundled` ([`Store::decline_bundled_once`]), or holding satellites of its own
    /// when the load was first asked for.
    pub declined: bool,
    /// Satellites inserted.
    pub satellites: u64,
    /// Records inserted.
    pub records: u64,
    /// Space-weather days inserted.
    pub space_weather_days: u64,
}

impl BundledLoad {
    /// The load of a database that has decided (`decision`, an `app_meta` key): nothing
    /// written, declined unless the data was loaded.
    fn decided(decision: &str) -> BundledLoad {
        BundledLoad {
            declined: decision != LOADED_KEY,
            ..BundledLoad::default()
        }
    }
}

/// What the database's first open decided about the bundled data, if it decided.
async fn bundled_decision(conn: &mut sqlx::SqliteConnection) -> StoreResult<Option<&'static str>> {
    let key: Option<String> = sqlx::query_scalar(
        "SELECT key FROM app_meta WHERE key IN (?, ?) ORDER BY key = ? DESC LIMIT 1",
    )
    .bind(LOADED_KEY)
    .bind(DECLINED_KEY)
    .bind(LOADED_KEY)
    .fetch_optional(&mut *conn)
    .await?;
    Ok(match key.as_deref() {
        Some(LOADED_KEY) => Some(LOADED_KEY),
        Some(_) => Some(DECLINED_KEY),
        None => None,
    })
}

/// Notes the database's decision about the bundled data in `app_meta`.
async fn note_bundled_decision(conn: &mut sqlx::SqliteConnection, key: &str) -> StoreResult<()> {
    sqlx::query(
        "INSERT INTO app_meta (key, value) VALUES (?, strftime('%Y-%m-%dT%H:%M:%SZ', 'now')) \
         ON CONFLICT (key) DO NOTHING",
    )
    .bind(key.to_owned())
    .execute(&mut *conn)
    .await?;
    Ok(())
}

impl Store {
    /// Loads the bundled satellites, records and space weather once per database, and
    /// only into a database that has neither had them nor been opened without them: the
    /// first call writes them and notes it in `app_meta`; later calls write nothing, so
    /// records an operator deleted stay deleted. A database first opened without them
    /// ([`Store::decline_bundled_once`]) never gets them, and one that already holds
    /// satellites of its own (created before the load was asked for) is noted as one
    /// without them and left alone: the bundled records are never merged into an
    /// operator's satellite of the same name.
    pub async fn load_bundled_once(
        &self,
        satellites: &[(Satellite, Vec<DailyRecord>)],
        space_weather: &[SpaceWeatherDay],
        source: &str,
    ) -> StoreResult<BundledLoad> {
        // A database that has decided is read, not written: every later start of it takes
        // no write lock here. (Read again under the lock: another process may have decided
        // in between.)
        if let Some(decided) = self.read_bundled_decision().await? {
            return Ok(BundledLoad::decided(decided));
        }
        let (_write, mut tx) = self.begin_write().await?;
        if let Some(decided) = bundled_decision(&mut tx).await? {
            return Ok(BundledLoad::decided(decided));
        }
        let own: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM satellites")
            .fetch_one(&mut *tx)
            .await?;
        if own > 0 {
            note_bundled_decision(&mut tx, DECLINED_KEY).await?;
            tx.commit().await?;
            return Ok(BundledLoad {
                declined: true,
                ..BundledLoad::default()
            });
        }
        let mut load = BundledLoad {
            loaded: true,
            ..BundledLoad::default()
        };
        for (sat, records) in satellites {
            insert_satellite_row(&mut *tx, sat).await?;
            load.satellites += 1;
            let id = satellite_id(&mut *tx, &sat.name).await?;
            for r in records {
                write_record(&mut tx, id, r, source, false).await?;
                load.records += 1;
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
        note_bundled_decision(&mut tx, LOADED_KEY).await?;
        tx.commit().await?;
        Ok(load)
    }

    /// Notes, at a database's first open without the bundled data (`--no-bundled`), that
    /// it is one without them: a later open that would load them
    /// ([`Store::load_bundled_once`]) leaves it alone. A database that already has them,
    /// or has been noted so, is unchanged. Returns whether the database is one without
    /// the bundled data.
    pub async fn decline_bundled_once(&self) -> StoreResult<bool> {
        match self.read_bundled_decision().await? {
            Some(LOADED_KEY) => return Ok(false),
            Some(_) => return Ok(true),
            None => {}
        }
        let (_write, mut tx) = self.begin_write().await?;
        let declined = match bundled_decision(&mut tx).await? {
            Some(LOADED_KEY) => false,
            Some(_) => true,
            None => {
                note_bundled_decision(&mut tx, DECLINED_KEY).await?;
                true
            }
        };
        tx.commit().await?;
        Ok(declined)
    }

    /// The database's decision about the bundled data, read without the write lock.
    async fn read_bundled_decision(&self) -> StoreResult<Option<&'static str>> {
        let mut conn = self.pool.acquire().await?;
        bundled_decision(&mut conn).await
    }
}

/// Why [`Store::open_loading_bundled`] failed.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// Opening, migrating or writing the database failed (shown as the store's error,
    /// which stays its source, so that a caller finds it in the chain).
    #[error("{0}")]
    Store(#[from] super::StoreError),
    /// The bundled data could not be parsed.
    #[error("{0}")]
    Bundled(String),
}

impl Store {
    /// Opens (creating and migrating) the database at `path` and, when `load_bundled`,
    /// loads the bundled SCD1/SCD2 satellites, records and space weather once per database
    /// (a second start adds nothing, and bundled records an operator deleted stay
    /// deleted). Space-weather spans are stored one row per day. The first open decides
    /// for good: a database first opened without `load_bundled` (`--no-bundled`), or
    /// holding satellites of its own by then, never gets the bundled data
    /// ([`Store::load_bundled_once`], [`Store::decline_bundled_once`]). Each step waits
    /// out another process's write lock for up to
    /// [`START_BUSY_WAIT`](super::sqlite_error::START_BUSY_WAIT) before it gives up busy;
    /// a database that has decided and needs no migration takes no write lock here.
    pub async fn open_loading_bundled(
        path: &std::path::Path,
        load_bundled: bool,
    ) -> Result<Store, OpenError> {
        use super::sqlite_error::{START_BUSY_WAIT, wait_out_busy};
        let store = wait_out_busy(
            "opening and migrating the database",
            START_BUSY_WAIT,
            || Store::open(path),
        )
        .await?;
        if load_bundled {
            let bundled = |e: crate::bundled::DataError| OpenError::Bundled(e.to_string());
            let mut satellites = Vec::new();
            for sat in crate::bundled::satellites().map_err(bundled)? {
                let records = crate::bundled::records(&sat.name).map_err(bundled)?;
                satellites.push((sat, records));
            }
            let days =
                SpaceWeatherDay::each_day_of(&crate::bundled::space_weather().map_err(bundled)?);
            let load = wait_out_busy("loading the bundled data", START_BUSY_WAIT, || {
                store.load_bundled_once(&satellites, &days, "bundled")
            })
            .await?;
            if load.loaded {
                tracing::info!(
                    satellites = load.satellites,
                    records = load.records,
                    space_weather_days = load.space_weather_days,
                    "loaded the bundled data (first start)"
                );
            } else if load.declined {
                tracing::info!(
                    "the bundled data is not loaded: this database was first opened without it (--no-bundled) or with satellites of its own"
                );
            }
        } else {
            wait_out_busy(
                "noting the database as one without the bundled data",
                START_BUSY_WAIT,
                || store.decline_bundled_once(),
            )
            .await?;
        }
        Ok(store)
    }
}
