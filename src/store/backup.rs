//! Online backups: `VACUUM INTO` copies the database as one read transaction sees it, so
//! the copy is consistent while the server goes on writing (in WAL mode readers and the
//! writer do not block each other): a transaction committed during the copy is in it
//! wholly or not at all.

use std::path::{Path, PathBuf};

use super::{Store, StoreError, StoreResult};

impl Store {
    /// Writes a consistent copy of the database to `target`, a plain, compacted database
    /// file (no `-wal` beside it).
    ///
    /// An existing `target` is refused ([`StoreError::Conflict`]) unless `replace`, and
    /// it is replaced only once the copy is complete: the copy is written beside it under
    /// a temporary name ([`partial_path`]) and renamed over it, so a failed backup leaves
    /// the earlier file as it was. The database's own file (by any path, or a hard link
    /// to it) is never a target ([`StoreError::Invalid`]): replacing it would leave the
    /// processes that have it open writing into a file that no longer has a name.
    pub async fn backup_to(&self, target: &Path, replace: bool) -> StoreResult<()> {
        if let Some(folder) = target.parent().filter(|p| !p.as_os_str().is_empty())
            && !folder.is_dir()
        {
            return Err(StoreError::Invalid(format!(
                "the folder {} of the backup {} does not exist",
                folder.display(),
                target.display()
            )));
        }
        let database: String =
            sqlx::query_scalar("SELECT file FROM pragma_database_list WHERE name = 'main'")
                .fetch_one(&self.pool)
                .await?;
        if let Some(file) = database_file(Path::new(&database), target) {
            return Err(StoreError::Invalid(format!(
                "{} is {file}; a backup is written to another file",
                target.display()
            )));
        }
        if target.exists() && !replace {
            return Err(StoreError::Conflict {
                entity: "backup file",
                key: target.display().to_string(),
            });
        }
        let partial = partial_path(target);
        remove_if_present(&partial)?;
        let partial_text = partial
            .to_str()
            .ok_or_else(|| StoreError::Invalid(format!("{} is not UTF-8", target.display())))?;
        let copied = sqlx::query("VACUUM INTO ?")
            .bind(partial_text.to_owned())
            .execute(&self.pool)
            .await;
        if let Err(e) = copied {
            let _ = remove_if_present(&partial);
            return Err(e.into());
        }
        std::fs::rename(&partial, target).map_err(|source| {
            let _ = remove_if_present(&partial);
            StoreError::File {
                path: target.to_path_buf(),
                source,
            }
        })
    }
}

/// The files SQLite keeps for the database at `database`, with what each is: the
/// database itself and, beside it, its write-ahead log, its shared-memory index and its
/// rollback journal (https://sqlite.org/tempfiles.html).
fn database_files(database: &Path) -> [(PathBuf, &'static str); 4] {
    let beside = |suffix: &str| {
        let mut name = database.as_os_str().to_owned();
        name.push(suffix);
        PathBuf::from(name)
    };
    [
        (database.to_path_buf(), "the database itself"),
        (beside("-wal"), "the database's write-ahead log"),
        (beside("-shm"), "the database's shared-memory index"),
        (beside("-journal"), "the database's rollback journal"),
    ]
}

/// What `target` is of the database's own files ([`database_files`]), if it is one: the
/// same device and inode by `stat` (any path to it, a hard link), or the same path once
/// its folder is canonical (a file SQLite may create there later) — never by opening a
/// file, as closing a descriptor of the database would drop this process's SQLite locks
/// (see `OpenedFile`). Replacing the write-ahead log would lose the writes it holds.
fn database_file(database: &Path, target: &Path) -> Option<&'static str> {
    let identity = |p: &Path| {
        std::fs::metadata(p)
            .ok()
            .and_then(|m| super::file_identity(&m))
    };
    let canonical = |p: &Path| {
        let folder = p
            .parent()
            .filter(|f| !f.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        Some(std::fs::canonicalize(folder).ok()?.join(p.file_name()?))
    };
    let target_identity = identity(target);
    let target_path = canonical(target);
    database_files(database)
        .into_iter()
        .find_map(|(file, what)| {
            let same_inode = target_identity.is_some() && identity(&file) == target_identity;
            let same_path = target_path.is_some() && canonical(&file) == target_path;
            (same_inode || same_path).then_some(what)
        })
}

/// Where [`Store::backup_to`] writes the copy before renaming it over `target`: a hidden
/// file beside it (same folder, hence the same file system, so the rename is atomic).
pub fn partial_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "backup".to_owned());
    target.with_file_name(format!(".{name}.partial"))
}

fn remove_if_present(path: &Path) -> StoreResult<()> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(StoreError::File {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}
