//! The `element_sets` table: a satellite's orbital element sets (TLE, CCSDS OMM), and
//! the records of a run with their elements filled from them.

use chrono::{NaiveDate, NaiveDateTime};

use super::{Store, StoreError, StoreResult, satellite_id};
use crate::domain::DailyRecord;
use crate::elements::{ElementFormat, ElementSet, ElementSetUse, fill_records};

/// Stored epoch format (microseconds, UTC).
const ELEMENT_EPOCH_FMT: &str = "%Y-%m-%dT%H:%M:%S%.6f";

/// What an element-set upload did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ElementSetsWritten {
    /// Sets whose epoch was new for the satellite.
    pub inserted: usize,
    /// Sets that replaced a stored set of the same epoch.
    pub replaced: usize,
    /// Sets that repeat an earlier set of the same upload as it is (archives repeat
    /// sets), taken once: `inserted + replaced + repeated` is the number of sets sent.
    pub repeated: usize,
}

/// An `element_sets` row.
#[derive(sqlx::FromRow)]
struct ElementSetRow {
    format: String,
    elements: String,
    source: String,
}

impl ElementSetRow {
    fn into_set(self) -> StoreResult<ElementSet> {
        let format = ElementFormat::from_name(&self.format)
            .ok_or_else(|| StoreError::Corrupt(format!("element-set format '{}'", self.format)))?;
        let elements: sgp4::Elements = serde_json::from_str(&self.elements)
            .map_err(|e| StoreError::Corrupt(format!("element set: {e}")))?;
        Ok(ElementSet {
            epoch: elements.datetime,
            norad_id: elements.norad_id,
            object_name: elements.object_name.clone(),
            format,
            source: self.source,
            elements,
        })
    }
}

/// The records of a run with the days that carry no elements filled from the element
/// sets, and which set each filled day used.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecords {
    /// The records, by date.
    pub records: Vec<DailyRecord>,
    /// One entry per day whose elements came from an element set.
    pub element_sets: Vec<ElementSetUse>,
}

impl Store {
    /// Stores element sets of a satellite in one transaction (all or nothing); a set
    /// with the epoch of a stored one replaces it. A satellite with a NORAD id takes only
    /// sets of that id ([`StoreError::ElementSetOfAnotherObject`] names the first other,
    /// and nothing is written): another object's orbit would silently change the torques
    /// and θ' of every day it is nearest to. A satellite without a NORAD id takes the
    /// sets of one object, that of its stored sets (of the upload's first set when it has
    /// none; [`StoreError::ElementSetsOfSeveralObjects`]). Likewise a satellite with an international
    /// designator takes no set carrying another
    /// ([`StoreError::ElementSetOfAnotherDesignator`]); a set carrying none is taken. The
    /// satellite's own designator is what the products name: a set never changes it.
    pub async fn put_element_sets(
        &self,
        satellite: &str,
        sets: &[ElementSet],
    ) -> StoreResult<ElementSetsWritten> {
        let (_write, mut tx) = self.begin_write().await?;
        let id = satellite_id(&mut *tx, satellite).await?;
        let (satellite_norad_id, satellite_designator): (Option<i64>, Option<String>) =
            sqlx::query_as(
                "SELECT norad_id, international_designator FROM satellites WHERE id = ?",
            )
            .bind(id)
            .fetch_one(&mut *tx)
            .await?;
        // One set per epoch: a set repeated as it is (archives repeat sets) is taken once,
        // two different sets of one epoch are refused.
        let mut first_of_epoch: std::collections::HashMap<String, usize> =
            std::collections::HashMap::new();
        let mut to_write: Vec<&ElementSet> = Vec::with_capacity(sets.len());
        for (k, set) in sets.iter().enumerate() {
            let epoch = set.epoch.format(ELEMENT_EPOCH_FMT).to_string();
            match first_of_epoch.get(&epoch) {
                Some(&first) if same_set(&sets[first - 1], set) => {}
                Some(&first) => {
                    return Err(StoreError::ElementSetEpochTwice {
                        set: k + 1,
                        first,
                        epoch,
                    });
                }
                None => {
                    first_of_epoch.insert(epoch, k + 1);
                    to_write.push(set);
                }
            }
        }
        let own_norad_id = satellite_norad_id.and_then(|n| u32::try_from(n).ok());
        // The object the satellite is: its NORAD id; without one, the object of its stored
        // sets (or, for its first upload, of the upload's first set), so that a group file
        // of several objects does not give its days other objects' orbits.
        let object = match own_norad_id {
            Some(own) => Some((u64::from(own), Whose::Own)),
            None => {
                let stored: Option<i64> = sqlx::query_scalar(
                    "SELECT norad_id FROM element_sets WHERE satellite_id = ? ORDER BY epoch_utc LIMIT 1",
                )
                .bind(id)
                .fetch_optional(&mut *tx)
                .await?;
                stored
                    .and_then(|n| u64::try_from(n).ok())
                    .map(|n| (n, Whose::StoredSets))
                    .or_else(|| sets.first().map(|s| (s.norad_id, Whose::FirstOfUpload)))
            }
        };
        if let Some((k, other)) = sets.iter().enumerate().find_map(|(k, set)| {
            Some((
                k,
                other_object(set, object.map(|(n, _)| n), satellite_designator.as_deref())?,
            ))
        }) {
            return Err(match (other, object) {
                (OtherObject::NoradId { set, own }, Some((_, Whose::Own))) => {
                    StoreError::ElementSetOfAnotherObject {
                        set: k + 1,
                        set_norad_id: set,
                        satellite_norad_id: u32::try_from(own).unwrap_or(u32::MAX),
                    }
                }
                (OtherObject::NoradId { set, own }, whose) => {
                    StoreError::ElementSetsOfSeveralObjects {
                        set: k + 1,
                        set_norad_id: set,
                        object_norad_id: own,
                        stored: matches!(whose, Some((_, Whose::StoredSets))),
                    }
                }
                (OtherObject::Designator { set, own }, _) => {
                    StoreError::ElementSetOfAnotherDesignator {
                        set: k + 1,
                        set_designator: set,
                        satellite_designator: own,
                    }
                }
            });
        }
        let mut written = ElementSetsWritten {
            inserted: 0,
            replaced: 0,
            repeated: sets.len() - to_write.len(),
        };
        for set in to_write {
            let json = serde_json::to_string(&set.elements)
                .map_err(|e| StoreError::Invalid(format!("element set: {e}")))?;
            let epoch = set.epoch.format(ELEMENT_EPOCH_FMT).to_string();
            let existed: Option<i64> = sqlx::query_scalar(
                "SELECT id FROM element_sets WHERE satellite_id = ? AND epoch_utc = ?",
            )
            .bind(id)
            .bind(&epoch)
            .fetch_optional(&mut *tx)
            .await?;
            sqlx::query(
                "INSERT INTO element_sets (satellite_id, epoch_utc, norad_id, object_name, format, elements, source) \
                 VALUES (?, ?, ?, ?, ?, ?, ?) \
                 ON CONFLICT (satellite_id, epoch_utc) DO UPDATE SET norad_id = excluded.norad_id, \
                 object_name = excluded.object_name, format = excluded.format, \
                 elements = excluded.elements, source = excluded.source",
            )
            .bind(id)
            .bind(&epoch)
            .bind(i64::try_from(set.norad_id).unwrap_or(i64::MAX))
            .bind(set.object_name.clone())
            .bind(set.format.as_str())
            .bind(json)
            .bind(set.source.clone())
            .execute(&mut *tx)
            .await?;
            if existed.is_some() {
                written.replaced += 1;
            } else {
                written.inserted += 1;
            }
        }
        tx.commit().await?;
        Ok(written)
    }

    /// A satellite's element sets, by epoch (404 for an unknown satellite).
    pub async fn list_element_sets(&self, satellite: &str) -> StoreResult<Vec<ElementSet>> {
        let id = satellite_id(&self.pool, satellite).await?;
        sets_of(&self.pool, id).await
    }

    /// Deletes the element set of `satellite` whose epoch is `epoch` (as listed, to the
    /// microsecond): a set of another object or a wrong one that no later upload replaces.
    /// [`StoreError::NotFound`] when the satellite or the set is not stored.
    pub async fn delete_element_set(
        &self,
        satellite: &str,
        epoch: &NaiveDateTime,
    ) -> StoreResult<()> {
        let id = satellite_id(&self.pool, satellite).await?;
        let epoch = epoch_text(epoch);
        let _write = self.write_permit().await?;
        let result =
            sqlx::query("DELETE FROM element_sets WHERE satellite_id = ? AND epoch_utc = ?")
                .bind(id)
                .bind(&epoch)
                .execute(&self.pool)
                .await?;
        if result.rows_affected() == 0 {
            return Err(StoreError::NotFound {
                entity: "element set",
                key: format!("{satellite}/{epoch}"),
            });
        }
        Ok(())
    }

    /// The records of a satellite up to `to` (all when `None`), the days without
    /// elements filled from its element sets ([`crate::elements::fill_records`]).
    pub async fn run_records(
        &self,
        satellite: &str,
        to: Option<NaiveDate>,
    ) -> StoreResult<RunRecords> {
        let records = self.list_records(satellite, None, to).await?;
        let sets = self.list_element_sets(satellite).await?;
        let (records, element_sets) = fill_records(&records, &sets);
        Ok(RunRecords {
            records,
            element_sets,
        })
    }
}

/// The stored epoch text of a set (ISO 8601, microseconds, UTC).
pub fn epoch_text(epoch: &NaiveDateTime) -> String {
    epoch.format(ELEMENT_EPOCH_FMT).to_string()
}

/// A set's epoch as [`epoch_text`] writes it (`YYYY-MM-DDTHH:MM:SS.ffffff`, UTC), or with
/// fewer or no decimals of the second; `None` for anything else.
pub fn parse_epoch_text(text: &str) -> Option<NaiveDateTime> {
    NaiveDateTime::parse_from_str(text, "%Y-%m-%dT%H:%M:%S%.f").ok()
}

/// The element sets of satellite row `id`, by epoch.
async fn sets_of<'e, E>(exec: E, id: i64) -> StoreResult<Vec<ElementSet>>
where
    E: sqlx::Executor<'e, Database = sqlx::Sqlite>,
{
    let rows: Vec<ElementSetRow> = sqlx::query_as(
        "SELECT format, elements, source FROM element_sets WHERE satellite_id = ? ORDER BY epoch_utc",
    )
    .bind(id)
    .fetch_all(exec)
    .await?;
    rows.into_iter().map(ElementSetRow::into_set).collect()
}

/// The stored sets of satellite row `id` that are of another object than a satellite
/// with NORAD id `norad_id` and international designator `designator` (each `None` when
/// the satellite gives none; a set carrying no designator agrees with any): the first of
/// them by epoch, with how many there are. Checked when a satellite's identity changes
/// ([`Store::update_satellite`]), as an upload is checked against it.
pub(super) async fn sets_of_another_object(
    conn: &mut sqlx::SqliteConnection,
    satellite: &str,
    id: i64,
    norad_id: Option<u32>,
    designator: Option<&str>,
) -> StoreResult<Option<StoredSetsOfAnotherObject>> {
    let others: Vec<(ElementSet, (&'static str, String))> = sets_of(&mut *conn, id)
        .await?
        .into_iter()
        .filter_map(|set| {
            let why = match other_object(&set, norad_id.map(u64::from), designator)? {
                OtherObject::NoradId { own, .. } => ("norad_id", own.to_string()),
                OtherObject::Designator { own, .. } => ("international_designator", own),
            };
            Some((set, why))
        })
        .collect();
    Ok(others
        .first()
        .map(|(first, (field, wanted))| StoredSetsOfAnotherObject {
            satellite: satellite.to_owned(),
            field,
            wanted: wanted.clone(),
            count: others.len(),
            first_epoch: epoch_text(&first.epoch),
            first_norad_id: first.norad_id,
            first_designator: first.international_designator(),
        }))
}

/// Where the NORAD id a satellite's element sets must carry comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Whose {
    /// The satellite's own.
    Own,
    /// A satellite without one: its stored sets'.
    StoredSets,
    /// A satellite without one and without sets: the upload's first set's.
    FirstOfUpload,
}

/// What makes an element set another object's than a satellite's.
enum OtherObject {
    /// The set's NORAD id is not the satellite's.
    NoradId {
        /// The set's.
        set: u64,
        /// The satellite's.
        own: u64,
    },
    /// The set carries an international designator that is not the satellite's.
    Designator {
        /// The set's (full form).
        set: String,
        /// The satellite's.
        own: String,
    },
}

/// Whether two sets are the same set: object, epoch and elements (a name line given to
/// one repeat and not to another does not make two sets).
fn same_set(a: &ElementSet, b: &ElementSet) -> bool {
    let unnamed = |s: &ElementSet| sgp4::Elements {
        object_name: None,
        ..s.elements.clone()
    };
    a.norad_id == b.norad_id && a.epoch == b.epoch && unnamed(a) == unnamed(b)
}

/// Whether `set` is of another object than a satellite with NORAD id `norad_id` and
/// international designator `designator` (each `None` when the satellite has none): by
/// NORAD id first; a set carrying no designator agrees with any. The one rule of an upload
/// ([`Store::put_element_sets`]) and of a change of the satellite's identity
/// ([`sets_of_another_object`]).
fn other_object(
    set: &ElementSet,
    norad_id: Option<u64>,
    designator: Option<&str>,
) -> Option<OtherObject> {
    if let Some(own) = norad_id
        && set.norad_id != own
    {
        return Some(OtherObject::NoradId {
            set: set.norad_id,
            own,
        });
    }
    let own = designator?;
    set.international_designator()
        .filter(|carried| carried != own)
        .map(|carried| OtherObject::Designator {
            set: carried,
            own: own.to_owned(),
        })
}

/// Stored element sets of another object than the one a satellite is being changed to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StoredSetsOfAnotherObject {
    /// The satellite.
    pub satellite: String,
    /// What the earliest of them disagrees with: `norad_id` or `international_designator`.
    pub field: &'static str,
    /// The satellite's new value of that field.
    pub wanted: String,
    /// How many stored sets disagree.
    pub count: usize,
    /// The earliest one's epoch (as listed).
    pub first_epoch: String,
    /// Its NORAD id.
    pub first_norad_id: u64,
    /// Its international designator, when it carries one.
    pub first_designator: Option<String>,
}

impl std::fmt::Display for StoredSetsOfAnotherObject {
    /// `N stored element set(s) of satellite 'S' are of another object than FIELD VALUE
    /// (the first of epoch E: NORAD id N[, designator D])`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} stored element set(s) of satellite '{}' are of another object than {} {} \
             (the first of epoch {}: NORAD id {}",
            self.count,
            self.satellite,
            self.field,
            self.wanted,
            self.first_epoch,
            self.first_norad_id
        )?;
        if let Some(d) = &self.first_designator {
            write!(f, ", designator {d}")?;
        }
        f.write_str(")")
    }
}
