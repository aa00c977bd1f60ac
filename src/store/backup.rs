//! Online backups: `VACUUM INTO` copies the database as one read transaction sees it, so
//! the copy is consistent while the server goes on writing (in WAL mode readers and the
//! writer do not block each other): a transaction committed during the copy is in it
//! wholly or not at all.

use std::path::Path;

use super::{Store, StoreError, StoreResult};

impl Store {
    /// Writes a consistent copy of the database to `target`, which must not exist (the
    /// caller removes it first to replace it). The copy is a plain, compacted database
    /// file (no `-wal` beside it).
    pub async fn backup_to(&self, target: &Path) -> StoreResult<()> {
        if target.exists() {
            return Err(StoreError::Conflict {
                entity: "backup file",
                key: target.display().to_string(),
            });
        }
        let path = target
            .to_str()
            .ok_or_else(|| StoreError::Invalid(format!("{} is not UTF-8", target.display())))?;
        sqlx::query("VACUUM INTO ?")
            .bind(path.to_owned())
            .execute(&self.pool)
            .await?;
        Ok(())
    }
}
