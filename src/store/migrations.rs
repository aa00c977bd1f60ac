//! The schema migrations, embedded in the binary so `spinaxis serve` needs no files
//! beside it.
//!
//! Each file in `migrations/` is listed here once, in order (`include_str!` makes the
//! build track its contents). Migrations are forward-only: a landed file's statements are
//! never edited; add the next `00NN_….sql` and a line below instead. A database keeps the
//! SHA-384 checksum of each migration's text as it ran and sqlx refuses to open it when a
//! file's differs, so a landed file whose comments are reworded keeps the checksum of its
//! text as it first ran ([`LANDED_CHECKSUMS`]); `regress_the_checksum_of_every_landed_migration`
//! pins them all.

use std::borrow::Cow;
use std::future::Future;
use std::pin::Pin;

use sqlx::error::BoxDynError;
use sqlx::migrate::{Migration, MigrationSource, MigrationType, Migrator};

/// (version, description, SQL) of every migration, in order.
const MIGRATIONS: &[(i64, &str, &str)] = &[
    (1, "init", include_str!("../../migrations/0001_init.sql")),
    (2, "jobs", include_str!("../../migrations/0002_jobs.sql")),
    (
        3,
        "job_leases",
        include_str!("../../migrations/0003_job_leases.sql"),
    ),
    (
        4,
        "element_sets",
        include_str!("../../migrations/0004_element_sets.sql"),
    ),
    (
        5,
        "prediction_uncertainty",
        include_str!("../../migrations/0005_prediction_uncertainty.sql"),
    ),
    (
        6,
        "filter_passes",
        include_str!("../../migrations/0006_filter_passes.sql"),
    ),
    (
        7,
        "work_jobs",
        include_str!("../../migrations/0007_work_jobs.sql"),
    ),
    (
        8,
        "satellite_ids",
        include_str!("../../migrations/0008_satellite_ids.sql"),
    ),
    (
        9,
        "alert_acknowledgement",
        include_str!("../../migrations/0009_alert_acknowledgement.sql"),
    ),
    (
        10,
        "list_paging",
        include_str!("../../migrations/0010_list_paging.sql"),
    ),
    (
        11,
        "satellite_norad_ids",
        include_str!("../../migrations/0011_satellite_norad_ids.sql"),
    ),
    (
        12,
        "satellite_international_designators",
        include_str!("../../migrations/0012_satellite_international_designators.sql"),
    ),
    (
        13,
        "latest_run_by_last_day",
        include_str!("../../migrations/0013_latest_run_by_last_day.sql"),
    ),
    (
        14,
        "job_requests",
        include_str!("../../migrations/0014_job_requests.sql"),
    ),
    (
        15,
        "acknowledged_last_date",
        include_str!("../../migrations/0015_acknowledged_last_date.sql"),
    ),
    (
        16,
        "alert_spin_rate_margins",
        include_str!("../../migrations/0016_alert_spin_rate_margins.sql"),
    ),
    (
        17,
        "forecasts_by_model",
        include_str!("../../migrations/0017_forecasts_by_model.sql"),
    ),
    (
        18,
        "latest_run_by_last_record",
        include_str!("../../migrations/0018_latest_run_by_last_record.sql"),
    ),
    (
        19,
        "runs_of_work_jobs",
        include_str!("../../migrations/0019_runs_of_work_jobs.sql"),
    ),
];

/// (version, SHA-384 in hex) of the migrations whose comments were reworded after they
/// landed: the checksum of the text that every database created before ran and recorded.
/// The statements are unchanged.
const LANDED_CHECKSUMS: &[(i64, &str)] = &[
    (
        1,
        "737783264e68ccb01d42b025d183a1cefd61face3adf8714c6ab82958c176f985703e37995c9146304aa89a1e40de7e6",
    ),
    (
        2,
        "3d89a263275aa3b90fd8313b59e38d0a448a505836a7ca668e42475a810a438982893924bbf78354cfa5a0fa173b0783",
    ),
];

/// The bytes of a hex string (two digits a byte); `None` if it is not one.
fn from_hex(hex: &str) -> Option<Vec<u8>> {
    if !hex.len().is_multiple_of(2) {
        return None;
    }
    (0..hex.len())
        .step_by(2)
        .map(|i| {
            hex.get(i..i + 2)
                .and_then(|b| u8::from_str_radix(b, 16).ok())
        })
        .collect()
}

/// The landed checksum of migration `version` when its comments were reworded
/// ([`LANDED_CHECKSUMS`]); `None` for a migration whose text is as it ran.
fn landed_checksum(version: i64) -> Result<Option<Vec<u8>>, BoxDynError> {
    LANDED_CHECKSUMS
        .iter()
        .find(|(v, _)| *v == version)
        .map(|(_, hex)| {
            from_hex(hex).ok_or_else(|| {
                BoxDynError::from(format!(
                    "the landed checksum of migration {version} is not hex"
                ))
            })
        })
        .transpose()
}

/// First line of a migration that sqlx must not wrap in a transaction (one that changes
/// `PRAGMA foreign_keys`, which is a no-op inside a transaction).
const NO_TRANSACTION: &str = "-- no-transaction";

/// The embedded migrations as an sqlx migration source.
#[derive(Debug)]
struct Embedded;

impl MigrationSource<'static> for Embedded {
    fn resolve(
        self,
    ) -> Pin<Box<dyn Future<Output = Result<Vec<Migration>, BoxDynError>> + Send + 'static>> {
        Box::pin(async {
            MIGRATIONS
                .iter()
                .map(|&(version, description, sql)| {
                    let migration = Migration::new(
                        version,
                        Cow::Borrowed(description),
                        MigrationType::Simple,
                        sqlx::SqlSafeStr::into_sql_str(sql),
                        // As sqlx's own file source: a first line `-- no-transaction`
                        // runs the file outside a transaction (it opens its own).
                        sql.starts_with(NO_TRANSACTION),
                    );
                    Ok(match landed_checksum(version)? {
                        Some(landed) => Migration {
                            checksum: Cow::Owned(landed),
                            ..migration
                        },
                        None => migration,
                    })
                })
                .collect()
        })
    }
}

/// A migrator over the embedded migrations.
pub async fn migrator() -> Result<Migrator, sqlx::migrate::MigrateError> {
    Migrator::new(Embedded).await
}

/// The migrator of the spinaxis that had the migrations before `version` only (with the
/// checksums its databases recorded): it builds the schema an older spinaxis left, which
/// the upgrade tests open with this one.
pub async fn migrator_before(version: i64) -> Result<Migrator, sqlx::migrate::MigrateError> {
    let mut m = migrator().await?;
    m.migrations = Cow::Owned(
        m.migrations
            .iter()
            .filter(|x| x.version < version)
            .cloned()
            .collect(),
    );
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checksum every database created so far recorded for each migration (SHA-384 of
    /// the text as it first ran, in hex). A change here locks those databases out: sqlx
    /// refuses a database whose recorded checksum differs from the migration's.
    const RECORDED_CHECKSUMS: [&str; 19] = [
        "737783264e68ccb01d42b025d183a1cefd61face3adf8714c6ab82958c176f985703e37995c9146304aa89a1e40de7e6",
        "3d89a263275aa3b90fd8313b59e38d0a448a505836a7ca668e42475a810a438982893924bbf78354cfa5a0fa173b0783",
        "8fce38b648a59939bd509dd5f397792a22820d802e5a71f4ddc09bfc3691717832b968f0364cfe0683230c8e63d0dbb7",
        "b439576175d2258918e45f5e7f86ef6ce8fd4931e29e82776db14b3f810fe634417a10012c69b5c538d1e8adda1b1825",
        "e2faef20303fe89bc8c6e000f8a05ce2d4cd3325ded235b8160a2502c0804649d90d1fb9723947465afb423cc50f5aaa",
        "32a8b53af4e27466fecfc68dfdc6f8f6fd491a7d891996d7e3ce4c46896533c5b27cae2dc12ce041a18ab2e7272700b4",
        "6b698fd1526c33fca1d5493aa0add3ff17094df651de96f0c4d2c55f9b5378ad3c9abb34a2f664aa134a95dcdb200f57",
        "ff861964a494c828419bab310105cf6d78b263f6b7d692bc2da306afbee55074b84bdd93d73f8806b018a7c07806f85a",
        "e2e6c3e0c79b57ca90785cce16c3877e710a4844fa5329820befd1531cc68767cf891937f8e9e34440e61e2d6f7cfed4",
        "38de280401c0afaee4795db7e02f556e35435119c047b3b245e6e49e454ca9627fd9c7ddf0574f1336188d5c8a2c5422",
        "89912b1b63f84f85695bc5ec8c668d3b30d619d8ce1e6801fcb09fe6bc3463814f13653b6a18339246209673e91272e5",
        "848631a612314a8eeda32c5061627898e46ceb1c65770be2f446d737f4963c4d8cb83e79b5a7e8f9dc13bb81558b66e0",
        "86e6d7a49886f50132c2bb425462a050e6f7405dd3383e81958bfb0f1840abf540d1ae6fdd8b381222499ce1f59c8e32",
        "8dce6892c7bcc375215796534decdb91b95662a5bb7a439d2f4e4fac9ff324532eafe6845fc3a4c4fda3693f700635a0",
        "d8c3c028a1e77eb70c6b3c76d918218ff1a292f5da471bceb4aacaf660508a57b89eda853a7dfe4b11b2e263a71a658a",
        "c0188912f3697b52817bce2da7510c49b239ec829df387f56bc77be572f30fb3cffab95daf6f2bcae6c5dfb92c4330ad",
        "b8254e3fc0cd010e4bb88c4d917a02f3e117faf0c24b57202a9c5a83c0d58b7ba1564fae84c2093ab9fd8d7f713ad924",
        "9b65ff5d23de70a3d6a260eba68d6cb6bf3ea80cac75f604e4cfa06c9ccdb4d1814db9b2c4ecafdc88cb861e82c15a7f",
        "18245d7a417d234e1d382307b1dcd5ce5b3746de3e4366dd988d54e5fecf9e1bb8d10f942aab390e00ca7400e980d37b",
    ];

    fn hex(bytes: &[u8]) -> String {
        bytes.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Every migration resolves to the checksum its databases recorded (a new migration
    /// adds its own line here once it lands).
    #[tokio::test]
    async fn regress_the_checksum_of_every_landed_migration() {
        let resolved = Embedded.resolve().await.expect("migrations resolve");
        let landed = RECORDED_CHECKSUMS.len();
        assert!(resolved.len() >= landed, "{} migrations", resolved.len());
        for (m, recorded) in resolved.iter().zip(RECORDED_CHECKSUMS) {
            assert_eq!(hex(&m.checksum), recorded, "migration {}", m.version);
        }
        // A reworded file's text now differs from what its databases ran: only its
        // landed checksum opens them.
        for (version, _) in LANDED_CHECKSUMS {
            let (_, _, sql) = MIGRATIONS.iter().find(|(v, ..)| v == version).unwrap();
            use sha2::Digest;
            assert_ne!(
                hex(&sha2::Sha384::digest(sql.as_bytes())),
                RECORDED_CHECKSUMS[*version as usize - 1]
            );
        }
    }

    #[test]
    fn hex_reads_two_digits_a_byte_and_refuses_anything_else() {
        assert_eq!(from_hex("00ff7a"), Some(vec![0, 255, 122]));
        assert_eq!(from_hex("0"), None);
        assert_eq!(from_hex("zz"), None);
    }

    /// Every file in `migrations/` is embedded, in version order, with nothing missing.
    #[test]
    fn every_migration_file_is_embedded_in_order() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/migrations");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .expect("migrations dir")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".sql"))
            .collect();
        files.sort();
        assert_eq!(files.len(), MIGRATIONS.len(), "files {files:?}");
        for (file, &(version, description, _)) in files.iter().zip(MIGRATIONS) {
            assert_eq!(file, &format!("{version:04}_{description}.sql"));
        }
    }
}
