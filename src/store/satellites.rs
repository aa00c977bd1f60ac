//! The `satellites` table: a satellite's physical and operational parameters.

use std::path::{Path, PathBuf};

use chrono::NaiveDateTime;

use super::{EPOCH_FMT, Store, StoreError, StoreResult, is_unique_violation, satellite_id};
use crate::domain::{OrbitalElementsDeg, Satellite};

#[derive(sqlx::FromRow)]
struct SatelliteRow {
    name: String,
    norad_id: Option<i64>,
    international_designator: Option<String>,
    inertia_x_kg_m2: f64,
    inertia_y_kg_m2: f64,
    inertia_z_kg_m2: f64,
    mass_kg: Option<f64>,
    static_margin_x_m: f64,
    static_margin_y_m: f64,
    static_margin_z_m: f64,
    cross_section_m2: f64,
    drag_coefficient: f64,
    eddy_coefficient_m4_ohm: f64,
    sun_aspect_min_deg: f64,
    sun_aspect_max_deg: f64,
    pointing_tolerance_deg: f64,
    spin_rate_tolerance_rpm: f64,
    ref_a_m: f64,
    ref_e: f64,
    ref_i_deg: f64,
    ref_raan_deg: f64,
    ref_argp_deg: f64,
    ref_mean_anomaly_deg: f64,
    reference_epoch_utc: String,
    active: bool,
}

impl SatelliteRow {
    fn into_domain(self) -> StoreResult<Satellite> {
        let reference_epoch = NaiveDateTime::parse_from_str(&self.reference_epoch_utc, EPOCH_FMT)
            .map_err(|e| {
            StoreError::Corrupt(format!("epoch '{}': {e}", self.reference_epoch_utc))
        })?;
        let norad_id = self
            .norad_id
            .map(|n| u32::try_from(n).map_err(|_| StoreError::Corrupt(format!("NORAD id {n}"))))
            .transpose()?;
        Ok(Satellite {
            name: self.name,
            norad_id,
            international_designator: self.international_designator,
            inertia_kg_m2: [
                self.inertia_x_kg_m2,
                self.inertia_y_kg_m2,
                self.inertia_z_kg_m2,
            ],
            mass_kg: self.mass_kg,
            static_margin_m: [
                self.static_margin_x_m,
                self.static_margin_y_m,
                self.static_margin_z_m,
            ],
            cross_section_m2: self.cross_section_m2,
            drag_coefficient: self.drag_coefficient,
            eddy_coefficient_m4_ohm: self.eddy_coefficient_m4_ohm,
            sun_aspect_min_deg: self.sun_aspect_min_deg,
            sun_aspect_max_deg: self.sun_aspect_max_deg,
            pointing_tolerance_deg: self.pointing_tolerance_deg,
            spin_rate_tolerance_rpm: self.spin_rate_tolerance_rpm,
            reference_elements: OrbitalElementsDeg {
                a_m: self.ref_a_m,
                e: self.ref_e,
                i_deg: self.ref_i_deg,
                raan_deg: self.ref_raan_deg,
                argp_deg: self.ref_argp_deg,
                mean_anomaly_deg: self.ref_mean_anomaly_deg,
            },
            reference_epoch,
            active: self.active,
        })
    }
}

/// `SELECT <every satellite column> FROM satellites <tail>` as one static string.
macro_rules! satellite_select {
    ($tail:literal $(,)?) => {
        concat!(
            "SELECT name, norad_id, international_designator, inertia_x_kg_m2, inertia_y_kg_m2, inertia_z_kg_m2, mass_kg, ",
            "static_margin_x_m, static_margin_y_m, static_margin_z_m, cross_section_m2, drag_coefficient, ",
            "eddy_coefficient_m4_ohm, sun_aspect_min_deg, sun_aspect_max_deg, pointing_tolerance_deg, ",
            "spin_rate_tolerance_rpm, ref_a_m, ref_e, ref_i_deg, ref_raan_deg, ref_argp_deg, ",
            "ref_mean_anomaly_deg, reference_epoch_utc, active FROM satellites ",
            $tail
        )
    };
}

pub(super) async fn insert_satellite_row<'e, E>(exec: E, s: &Satellite) -> Result<(), sqlx::Error>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    // The next id never given to a satellite (migrations/0008_satellite_ids.sql), so that
    // a satellite created again under a deleted one's name is another row.
    let query = sqlx::query(
        "INSERT INTO satellites (id, name, norad_id, international_designator, inertia_x_kg_m2, inertia_y_kg_m2, inertia_z_kg_m2, \
         mass_kg, static_margin_x_m, static_margin_y_m, static_margin_z_m, cross_section_m2, \
         drag_coefficient, eddy_coefficient_m4_ohm, sun_aspect_min_deg, sun_aspect_max_deg, \
         pointing_tolerance_deg, spin_rate_tolerance_rpm, ref_a_m, ref_e, ref_i_deg, ref_raan_deg, \
         ref_argp_deg, ref_mean_anomaly_deg, reference_epoch_utc, active) \
         VALUES ((SELECT MAX(last_id, (SELECT COALESCE(MAX(id), 0) FROM satellites)) + 1 \
         FROM satellite_ids WHERE singleton = 1), \
         ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    )
    .bind(s.name.clone());
    bind_satellite_parameters(query, s).execute(exec).await?;
    Ok(())
}

/// Binds a satellite's parameters, `norad_id` through `active` in the order the insert and
/// the update name their columns — shared by both so a new column is bound once.
fn bind_satellite_parameters<'q>(
    query: sqlx::query::Query<'q, sqlx::Sqlite, sqlx::sqlite::SqliteArguments>,
    s: &Satellite,
) -> sqlx::query::Query<'q, sqlx::Sqlite, sqlx::sqlite::SqliteArguments> {
    query
        .bind(s.norad_id.map(i64::from))
        .bind(s.international_designator.clone())
        .bind(s.inertia_kg_m2[0])
        .bind(s.inertia_kg_m2[1])
        .bind(s.inertia_kg_m2[2])
        .bind(s.mass_kg)
        .bind(s.static_margin_m[0])
        .bind(s.static_margin_m[1])
        .bind(s.static_margin_m[2])
        .bind(s.cross_section_m2)
        .bind(s.drag_coefficient)
        .bind(s.eddy_coefficient_m4_ohm)
        .bind(s.sun_aspect_min_deg)
        .bind(s.sun_aspect_max_deg)
        .bind(s.pointing_tolerance_deg)
        .bind(s.spin_rate_tolerance_rpm)
        .bind(s.reference_elements.a_m)
        .bind(s.reference_elements.e)
        .bind(s.reference_elements.i_deg)
        .bind(s.reference_elements.raan_deg)
        .bind(s.reference_elements.argp_deg)
        .bind(s.reference_elements.mean_anomaly_deg)
        .bind(s.reference_epoch.format(EPOCH_FMT).to_string())
        .bind(s.active)
}

/// The satellite other than `name` that holds NORAD id `norad_id`, if any.
async fn norad_id_holder<'e, E>(exec: E, norad_id: u32, name: &str) -> StoreResult<Option<String>>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    Ok(sqlx::query_scalar(
        "SELECT name FROM satellites WHERE norad_id = ? AND name <> ? ORDER BY name LIMIT 1",
    )
    .bind(i64::from(norad_id))
    .bind(name.to_owned())
    .fetch_optional(exec)
    .await?)
}

/// The satellite other than `name` that holds international designator `designator`, if
/// any.
async fn designator_holder<'e, E>(
    exec: E,
    designator: &str,
    name: &str,
) -> StoreResult<Option<String>>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    Ok(sqlx::query_scalar(
        "SELECT name FROM satellites WHERE international_designator = ? AND name <> ? \
         ORDER BY name LIMIT 1",
    )
    .bind(designator.to_owned())
    .bind(name.to_owned())
    .fetch_optional(exec)
    .await?)
}

impl Store {
    /// Every satellite, by name.
    pub async fn list_satellites(&self) -> StoreResult<Vec<Satellite>> {
        let sql: &'static str = satellite_select!("ORDER BY name");
        let rows: Vec<SatelliteRow> = sqlx::query_as(sql).fetch_all(&self.pool).await?;
        rows.into_iter().map(SatelliteRow::into_domain).collect()
    }

    /// One satellite by name.
    pub async fn get_satellite(&self, name: &str) -> StoreResult<Satellite> {
        let sql: &'static str = satellite_select!("WHERE name = ?");
        let row: Option<SatelliteRow> = sqlx::query_as(sql)
            .bind(name.to_owned())
            .fetch_optional(&self.pool)
            .await?;
        row.ok_or_else(|| StoreError::NotFound {
            entity: "satellite",
            key: name.to_owned(),
        })?
        .into_domain()
    }

    /// The row id of satellite `name`: a satellite deleted and created again under the
    /// same name has another id, never one given before (migration 0008);
    /// [`StoreError::NotFound`] when there is none.
    pub async fn satellite_row_id(&self, name: &str) -> StoreResult<i64> {
        satellite_id(&self.pool, name).await
    }

    /// Adds a satellite; [`StoreError::Conflict`] naming the satellite that has the name
    /// already, compared without regard to case: `scd1` beside `SCD1` would share the
    /// products folder on a case-insensitive file system and be told apart by operators
    /// by case alone. [`StoreError::NoradIdTaken`] and
    /// [`StoreError::InternationalDesignatorTaken`] name the satellite holding the NORAD id
    /// or the international designator asked for.
    pub async fn create_satellite(&self, s: &Satellite) -> StoreResult<()> {
        let (_write, mut tx) = self.begin_write().await?;
        let taken: Option<String> =
            sqlx::query_scalar("SELECT name FROM satellites WHERE name = ? COLLATE NOCASE LIMIT 1")
                .bind(&s.name)
                .fetch_optional(&mut *tx)
                .await?;
        let conflict = |existing: String| StoreError::Conflict {
            entity: "satellite",
            key: existing,
        };
        if let Some(existing) = taken {
            return Err(conflict(existing));
        }
        if let Some(norad_id) = s.norad_id
            && let Some(holder) = norad_id_holder(&mut *tx, norad_id, &s.name).await?
        {
            return Err(StoreError::NoradIdTaken { norad_id, holder });
        }
        if let Some(designator) = &s.international_designator
            && let Some(holder) = designator_holder(&mut *tx, designator, &s.name).await?
        {
            return Err(StoreError::InternationalDesignatorTaken {
                designator: designator.clone(),
                holder,
            });
        }
        insert_satellite_row(&mut *tx, s).await.map_err(|e| {
            if is_unique_violation(&e) {
                conflict(s.name.clone())
            } else {
                e.into()
            }
        })?;
        tx.commit().await?;
        Ok(())
    }

    /// Replaces the parameters of the satellite called `name` (its name stays);
    /// [`StoreError::NoradIdTaken`] when its NORAD id changes to one another satellite
    /// holds, [`StoreError::InternationalDesignatorTaken`] likewise for its international
    /// designator.
    pub async fn update_satellite(&self, name: &str, s: &Satellite) -> StoreResult<()> {
        let (_write, mut tx) = self.begin_write().await?;
        let row: Option<(i64, Option<i64>, Option<String>, bool)> = sqlx::query_as(
            "SELECT id, norad_id, international_designator, active FROM satellites WHERE name = ?",
        )
        .bind(name.to_owned())
        .fetch_optional(&mut *tx)
        .await?;
        let Some((id, current, current_designator, was_active)) = row else {
            return Err(StoreError::NotFound {
                entity: "satellite",
                key: name.to_owned(),
            });
        };
        // A satellite keeps the NORAD id it has even where a database written before the
        // rule lets another share it (`spinaxis db check` lists those).
        if let Some(norad_id) = s.norad_id
            && current != Some(i64::from(norad_id))
            && let Some(holder) = norad_id_holder(&mut *tx, norad_id, name).await?
        {
            return Err(StoreError::NoradIdTaken { norad_id, holder });
        }
        if let Some(designator) = &s.international_designator
            && let Some(holder) = designator_holder(&mut *tx, designator, name).await?
        {
            return Err(StoreError::InternationalDesignatorTaken {
                designator: designator.clone(),
                holder,
            });
        }
        // A new identity must be the stored element sets' object (as an upload must be
        // the satellite's): each check only when that part changes, so that a database
        // written before the upload rule still takes edits of other parameters.
        let new_norad_id = s.norad_id.filter(|n| current != Some(i64::from(*n)));
        let new_designator = s
            .international_designator
            .as_deref()
            .filter(|d| current_designator.as_deref() != Some(*d));
        if (new_norad_id.is_some() || new_designator.is_some())
            && let Some(sets) = super::element_sets::sets_of_another_object(
                &mut tx,
                name,
                id,
                new_norad_id,
                new_designator,
            )
            .await?
        {
            return Err(StoreError::StoredElementSetsOfAnotherObject(Box::new(sets)));
        }
        let query = sqlx::query(
            "UPDATE satellites SET norad_id = ?, international_designator = ?, inertia_x_kg_m2 = ?, inertia_y_kg_m2 = ?, \
             inertia_z_kg_m2 = ?, mass_kg = ?, static_margin_x_m = ?, static_margin_y_m = ?, \
             static_margin_z_m = ?, cross_section_m2 = ?, drag_coefficient = ?, \
             eddy_coefficient_m4_ohm = ?, sun_aspect_min_deg = ?, sun_aspect_max_deg = ?, \
             pointing_tolerance_deg = ?, spin_rate_tolerance_rpm = ?, ref_a_m = ?, ref_e = ?, \
             ref_i_deg = ?, ref_raan_deg = ?, ref_argp_deg = ?, ref_mean_anomaly_deg = ?, \
             reference_epoch_utc = ?, active = ?, updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') \
             WHERE name = ?",
        );
        bind_satellite_parameters(query, s)
            .bind(name.to_owned())
            .execute(&mut *tx)
            .await?;
        // A satellite taken out of service has no alert anyone acts on: its open alerts
        // are resolved with it (a night after it is active again finds what still holds).
        if was_active && !s.active {
            sqlx::query(
                "UPDATE alerts SET resolved_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now'), \
                 updated_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') \
                 WHERE satellite_id = ? AND resolved_at IS NULL",
            )
            .bind(id)
            .execute(&mut *tx)
            .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Deletes a satellite and its runs. With records it refuses
    /// ([`StoreError::HasRecords`]) unless `cascade`, which deletes them too.
    ///
    /// Returns the products folders its stored nights' files were written to (the folder
    /// above `<name>/` of each stored product's path; a nightly run with a folder of its
    /// own, `spinaxis nightly --products-dir`, is among them), so that the caller can
    /// remove the files the store no longer holds a night for.
    pub async fn delete_satellite(&self, name: &str, cascade: bool) -> StoreResult<Vec<PathBuf>> {
        let (_write, mut tx) = self.begin_write().await?;
        let id = satellite_id(&mut *tx, name).await?;
        let records: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM records WHERE satellite_id = ?")
                .bind(id)
                .fetch_one(&mut *tx)
                .await?;
        if records > 0 && !cascade {
            return Err(StoreError::HasRecords {
                name: name.to_owned(),
                records,
            });
        }
        let paths: Vec<String> = sqlx::query_scalar(
            "SELECT DISTINCT path FROM products WHERE satellite_id = ? AND path IS NOT NULL",
        )
        .bind(id)
        .fetch_all(&mut *tx)
        .await?;
        sqlx::query("DELETE FROM records WHERE satellite_id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        sqlx::query("DELETE FROM satellites WHERE id = ?")
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        let mut folders: Vec<PathBuf> = paths
            .iter()
            .filter_map(|p| Path::new(p).parent()?.parent().map(Path::to_path_buf))
            .collect();
        folders.sort();
        folders.dedup();
        Ok(folders)
    }
}
