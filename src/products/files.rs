//! Where the nightly products go on disk: `<products-dir>/<satellite>/<file>` and
//! `<products-dir>/<satellite>/latest.<format>`, nowhere else.
//!
//! The path is built from the satellite's name and then checked, before anything is
//! created or written: every component below the products directory must be a plain name
//! (no `..`, `.`, root or prefix), the satellite's name must match
//! [`crate::domain::SATELLITE_NAME_PATTERN`], and once the satellite's folder exists its
//! real (symlink-resolved) location must still be inside the real products directory.

use std::path::{Component, Path, PathBuf};

use chrono::NaiveDate;

use crate::domain::is_valid_satellite_name;

/// Why a product file was not written.
#[derive(Debug, thiserror::Error)]
pub enum ProductFileError {
    /// The satellite's name cannot be a folder name under the products directory.
    #[error("satellite name '{name}' is not a safe folder name ({rule})", rule = crate::domain::SATELLITE_NAME_RULE)]
    UnsafeName {
        /// The refused name.
        name: String,
    },
    /// The built path would leave the products directory.
    #[error("product path {path} is outside the products directory {products_dir}")]
    OutsideProductsDir {
        /// The refused path.
        path: PathBuf,
        /// The products directory.
        products_dir: PathBuf,
    },
    /// The file system refused.
    #[error("writing {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A `latest.<format>` of an earlier night could not be removed.
    #[error("removing {path}: {source}")]
    Remove {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// `<products_dir>/<satellite>/<file_name>`, refused unless it stays inside
/// `products_dir` by its components alone (no `..`, `.`, root or prefix below it).
pub fn product_path(
    products_dir: &Path,
    satellite: &str,
    file_name: &str,
) -> Result<PathBuf, ProductFileError> {
    if !is_valid_satellite_name(satellite) {
        return Err(ProductFileError::UnsafeName {
            name: satellite.to_owned(),
        });
    }
    let path = products_dir.join(satellite).join(file_name);
    let outside = || ProductFileError::OutsideProductsDir {
        path: path.clone(),
        products_dir: products_dir.to_path_buf(),
    };
    let below = path.strip_prefix(products_dir).map_err(|_| outside())?;
    let components: Vec<Component> = below.components().collect();
    if components.len() != 2 || !components.iter().all(|c| matches!(c, Component::Normal(_))) {
        return Err(outside());
    }
    Ok(path)
}

/// A satellite's folder under the products directory, locked for the holder (an
/// exclusive lock on the folder itself, [`std::fs::File::lock`]: between the threads of
/// a process and between processes, e.g. `spinaxis serve` and `spinaxis nightly`) until
/// dropped. Every write and removal of a product goes through it, so two nights written
/// at once do not interleave and the holder may decide, from the store, whether its night
/// is still the newest just before it writes `latest.*`. Taking it removes the temporary
/// files (`*.tmp`, and any link so named) a writer stopped by a crash left: no writer
/// holds them.
#[derive(Debug)]
pub struct SatelliteFolder {
    products_dir: PathBuf,
    satellite: String,
    /// The folder, open: what is locked and what is synced after a rename.
    handle: std::fs::File,
}

/// Locks `<products_dir>/<satellite>` (created if needed, checked to be inside the
/// products directory), waiting for a writer that holds it; see [`SatelliteFolder`].
pub fn lock_satellite_folder(
    products_dir: &Path,
    satellite: &str,
) -> Result<SatelliteFolder, ProductFileError> {
    // the name is checked before anything is created
    product_path(products_dir, satellite, "latest")?;
    satellite_dir(products_dir, satellite)?;
    let dir = products_dir.join(satellite);
    let handle = open_folder(&dir)?;
    handle.lock().map_err(io(&dir))?;
    let folder = SatelliteFolder {
        products_dir: products_dir.to_path_buf(),
        satellite: satellite.to_owned(),
        handle,
    };
    folder.remove_leftovers()?;
    Ok(folder)
}

/// The folder opened for its lock and for syncing its entries: the folder itself on Unix;
/// elsewhere, where a folder cannot be opened as a file, a lock file in it.
fn open_folder(dir: &Path) -> Result<std::fs::File, ProductFileError> {
    #[cfg(unix)]
    let opened = std::fs::File::open(dir).map_err(io(dir));
    #[cfg(not(unix))]
    let opened = {
        let lock = dir.join(".lock");
        std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock)
            .map_err(io(&lock))
    };
    opened
}

impl SatelliteFolder {
    fn dir(&self) -> PathBuf {
        self.products_dir.join(&self.satellite)
    }

    /// Removes the `*.tmp` files in the folder: a writer holding the lock renames its own
    /// before releasing it, so any left is from a writer that stopped mid-write.
    fn remove_leftovers(&self) -> Result<(), ProductFileError> {
        let dir = self.dir();
        for entry in std::fs::read_dir(&dir).map_err(io(&dir))? {
            let entry = entry.map_err(io(&dir))?;
            let path = entry.path();
            // The entry itself, not what a link points at: a dangling or outside link
            // named `*.tmp` is removed as a leftover (the link, never its target).
            let kind = std::fs::symlink_metadata(&path).map(|m| m.file_type());
            let leftover = kind.is_ok_and(|k| k.is_file() || k.is_symlink());
            if path.extension().is_some_and(|e| e == "tmp") && leftover {
                match std::fs::remove_file(&path) {
                    Ok(()) => {
                        tracing::info!(path = %path.display(), "removed a product file left half-written")
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(source) => return Err(ProductFileError::Remove { path, source }),
                }
            }
        }
        Ok(())
    }

    /// Writes `<folder>/<file_name>` durably: a temporary file, synced to disk, renamed
    /// into place, then the folder synced (so that after a power cut the name points at
    /// the whole text or at the file it replaced, never at a short one). Readers never see
    /// a half-written product. Returns its path.
    pub fn write(&self, file_name: &str, text: &str) -> Result<PathBuf, ProductFileError> {
        use std::io::Write;
        let target = product_path(&self.products_dir, &self.satellite, file_name)?;
        // A new file of a random name, created exclusively (never through a link left in
        // the folder), removed if the write fails before its rename.
        let dir = self.dir();
        let prefix = format!(".{file_name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        // The mode of any file the process creates (0666 less the umask, as open(2)
        // applies it), not tempfile's private 0600: the rename keeps the temporary file's
        // mode, and the products are for other accounts to read.
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(
            ORDINARY_FILE_MODE,
        ));
        let mut file = builder.tempfile_in(&dir).map_err(io(&dir))?;
        let tmp = file.path().to_path_buf();
        file.write_all(text.as_bytes()).map_err(io(&tmp))?;
        file.as_file().sync_all().map_err(io(&tmp))?;
        file.persist(&target).map_err(|e| io(&target)(e.error))?;
        self.sync()?;
        Ok(target)
    }

    /// Removes `<folder>/latest.<format>` (none there is fine): the newest night has no
    /// product of that format, and the `latest.*` files are one night's set, so an
    /// earlier night's must not stay beside them.
    pub fn remove_latest(&self, format: &str) -> Result<(), ProductFileError> {
        self.remove(&format!("latest.{format}"))
    }

    /// Removes `<folder>/<file_name>` (none there is fine; a link is removed, never what
    /// it points at) and syncs the folder.
    fn remove(&self, file_name: &str) -> Result<(), ProductFileError> {
        let path = product_path(&self.products_dir, &self.satellite, file_name)?;
        match std::fs::remove_file(&path) {
            Ok(()) => self.sync(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(source) => Err(ProductFileError::Remove { path, source }),
        }
    }

    /// Writes the products of the night of `for_date`, `(format, file name, text)` each:
    /// the dated files and, when `latest` (the night is the newest stored),
    /// `latest.<format>` of each, the newest night's set. A format of `formats` the night
    /// lacks is removed first: its dated file of that date (an earlier run of the same
    /// night, e.g. by a model with a covariance, wrote it) and, when `latest`, its
    /// `latest.<format>`, so a reader never pairs the night's files with another run's
    /// or night's. Every removal is synced before the first write, so the folder only
    /// ever shows the earlier run's set less a file, then the new set. Returns the dated
    /// paths. The first failure stops it.
    pub fn write_night(
        &self,
        for_date: NaiveDate,
        products: &[(&str, &str, &str)],
        latest: bool,
        formats: &[&str],
    ) -> Result<Vec<PathBuf>, ProductFileError> {
        for format in formats {
            if !products.iter().any(|(f, _, _)| f == format) {
                self.remove(&dated_file_name(&self.satellite, for_date, format))?;
                if latest {
                    self.remove_latest(format)?;
                }
            }
        }
        let mut dated = Vec::with_capacity(products.len());
        for (format, file_name, text) in products {
            dated.push(self.write(file_name, text)?);
            if latest {
                self.write(&format!("latest.{format}"), text)?;
            }
        }
        Ok(dated)
    }

    /// Removes every product file of the folder — `latest.<format>` and
    /// `<satellite>_<YYYY-MM-DD>.<format>` of each of `formats` — and nothing else (files
    /// of other names stay; a link is removed, never what it points at; the folder stays,
    /// as its lock lives on it). For a deleted satellite: the store no longer holds any of
    /// its nights, so the folder must not show one. Returns the removed file names,
    /// sorted.
    pub fn remove_all_products(&self, formats: &[&str]) -> Result<Vec<String>, ProductFileError> {
        let dir = self.dir();
        let mut removed = Vec::new();
        for entry in std::fs::read_dir(&dir).map_err(io(&dir))? {
            let entry = entry.map_err(io(&dir))?;
            let Some(name) = entry.file_name().to_str().map(str::to_owned) else {
                continue;
            };
            let kind = std::fs::symlink_metadata(entry.path()).map(|m| m.file_type());
            let file_or_link = kind.is_ok_and(|k| k.is_file() || k.is_symlink());
            if file_or_link && is_product_file_name(&self.satellite, &name, formats) {
                self.remove(&name)?;
                removed.push(name);
            }
        }
        removed.sort();
        Ok(removed)
    }

    /// Whether the folder holds a dated product (of `formats`) of a night after `for_date`:
    /// then its `latest.*` are that later night's, whatever a store says (a night run on a
    /// throw-away database, `spinaxis nightly --records`, has no later night stored).
    pub fn later_night_written(
        &self,
        for_date: NaiveDate,
        formats: &[&str],
    ) -> Result<bool, ProductFileError> {
        let dir = self.dir();
        for entry in std::fs::read_dir(&dir).map_err(io(&dir))? {
            let entry = entry.map_err(io(&dir))?;
            let later = entry.file_name().to_str().is_some_and(|name| {
                dated_product_night(&self.satellite, name, formats).is_some_and(|d| d > for_date)
            });
            if later {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Syncs the folder's entries (the renames and removals) to disk (Unix).
    fn sync(&self) -> Result<(), ProductFileError> {
        #[cfg(unix)]
        self.handle.sync_all().map_err(io(&self.dir()))?;
        Ok(())
    }
}

/// The mode a file the process creates gets before the umask (`File::create`'s).
#[cfg(unix)]
const ORDINARY_FILE_MODE: u32 = 0o666;

/// The dated product file of a night: `<satellite>_<YYYY-MM-DD>.<format>`.
pub fn dated_file_name(satellite: &str, for_date: NaiveDate, format: &str) -> String {
    format!("{satellite}_{for_date}.{format}")
}

/// The formats of a night's products: AEM and CSV always, the ACM when every forecast
/// day has an axis covariance.
pub const PRODUCT_FORMATS: [&str; 3] = ["aem", "csv", "acm"];

/// Whether `name` is one of the satellite's product files: `latest.<format>` or
/// `<satellite>_<YYYY-MM-DD>.<format>` with `format` among `formats`.
fn is_product_file_name(satellite: &str, name: &str, formats: &[&str]) -> bool {
    name.rsplit_once('.')
        .is_some_and(|(stem, format)| stem == "latest" && formats.contains(&format))
        || dated_product_night(satellite, name, formats).is_some()
}

/// The night of a dated product file `<satellite>_<YYYY-MM-DD>.<format>` (`format` among
/// `formats`), or `None` for any other name.
fn dated_product_night(satellite: &str, name: &str, formats: &[&str]) -> Option<NaiveDate> {
    let (stem, format) = name.rsplit_once('.')?;
    if !formats.contains(&format) {
        return None;
    }
    let date = stem
        .strip_prefix(satellite)?
        .strip_prefix('_')
        .and_then(|date| NaiveDate::parse_from_str(date, "%Y-%m-%d").ok())?;
    (dated_file_name(satellite, date, format) == name).then_some(date)
}

/// A file system error on `path`.
fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ProductFileError + use<> {
    let path = path.to_path_buf();
    move |source| ProductFileError::Io { path, source }
}

/// Writes `<products_dir>/<satellite>/<file_name>` and, when `latest`, `<…>/latest.<format>`
/// (the caller's product is the newest night's), each durably through a temporary file
/// renamed into place, under the folder's lock ([`SatelliteFolder::write`]). Returns the
/// dated path.
pub fn write_product_files(
    products_dir: &Path,
    satellite: &str,
    file_name: &str,
    format: &str,
    text: &str,
    latest: bool,
) -> Result<PathBuf, ProductFileError> {
    let folder = lock_satellite_folder(products_dir, satellite)?;
    let dated = folder.write(file_name, text)?;
    if latest {
        folder.write(&format!("latest.{format}"), text)?;
    }
    Ok(dated)
}

/// Creates `<products_dir>/<satellite>` if needed and checks that its real location is
/// inside the real products directory (a symlink planted in the products directory must
/// not redirect writes or removals).
fn satellite_dir(products_dir: &Path, satellite: &str) -> Result<(), ProductFileError> {
    let dir = products_dir.join(satellite);
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let real_root = products_dir.canonicalize().map_err(io(products_dir))?;
    let real_dir = dir.canonicalize().map_err(io(&dir))?;
    if real_dir.parent() != Some(real_root.as_path()) {
        return Err(ProductFileError::OutsideProductsDir {
            path: real_dir,
            products_dir: real_root,
        });
    }
    Ok(())
}

/// Removes a deleted satellite's product files from `<products_dir>/<satellite>` under
/// the folder's lock ([`SatelliteFolder::remove_all_products`] of [`PRODUCT_FORMATS`]); a
/// satellite that never had a folder there (or a name that cannot be one) has none, and
/// nothing is created. Returns the removed file names.
pub fn remove_satellite_products(
    products_dir: &Path,
    satellite: &str,
) -> Result<Vec<String>, ProductFileError> {
    let dir = product_path(products_dir, satellite, "latest")
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf));
    let Some(dir) = dir else {
        return Ok(Vec::new());
    };
    match std::fs::symlink_metadata(&dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => return Err(ProductFileError::Io { path: dir, source }),
        Ok(_) => {}
    }
    lock_satellite_folder(products_dir, satellite)?.remove_all_products(&PRODUCT_FORMATS)
}

/// Removes `<products_dir>/<satellite>/latest.<format>` (none there is fine) under the
/// folder's lock ([`SatelliteFolder::remove_latest`]).
pub fn remove_latest_product(
    products_dir: &Path,
    satellite: &str,
    format: &str,
) -> Result<(), ProductFileError> {
    lock_satellite_folder(products_dir, satellite)?.remove_latest(format)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_would_leave_the_products_dir_are_refused() {
        let root = Path::new("/srv/products");
        for name in ["..", ".", "...", "-", "CON", "a/../..", "/etc", ""] {
            assert!(product_path(root, name, "x.aem").is_err(), "{name}");
        }
        assert!(matches!(
            product_path(root, "SCD1", "../x.aem"),
            Err(ProductFileError::OutsideProductsDir { .. })
        ));
        assert!(matches!(
            product_path(root, "SCD1", "/etc/passwd"),
            Err(ProductFileError::OutsideProductsDir { .. })
        ));
        assert_eq!(
            product_path(root, "SCD1", "SCD1_1993-08-05.aem").unwrap(),
            Path::new("/srv/products/SCD1/SCD1_1993-08-05.aem")
        );
    }

    #[test]
    fn products_are_written_inside_the_products_dir() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("products");
        std::fs::create_dir_all(&root).unwrap();
        let dated =
            write_product_files(&root, "SCD1", "SCD1_1993-08-05.aem", "aem", "text", true).unwrap();
        assert_eq!(dated, root.join("SCD1/SCD1_1993-08-05.aem"));
        assert_eq!(
            std::fs::read_to_string(root.join("SCD1/latest.aem")).unwrap(),
            "text"
        );
        assert!(write_product_files(&root, "..", "x.aem", "aem", "t", true).is_err());
        assert!(!dir.path().join("latest.aem").exists());
    }

    #[test]
    fn a_product_left_half_written_by_a_crash_is_removed_at_the_next_write() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("products");
        let folder = root.join("SCD1");
        std::fs::create_dir_all(&folder).unwrap();
        // a writer stopped between its write and its rename, of another night and of
        // the same file
        std::fs::write(folder.join("SCD1_1993-08-04.aem.tmp"), "half").unwrap();
        std::fs::write(folder.join("latest.aem.tmp"), "half").unwrap();
        write_product_files(&root, "SCD1", "SCD1_1993-08-05.aem", "aem", "text", true).unwrap();
        let mut names: Vec<String> = std::fs::read_dir(&folder)
            .unwrap()
            .map(|f| f.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["SCD1_1993-08-05.aem", "latest.aem"]);
        assert_eq!(
            std::fs::read_to_string(folder.join("latest.aem")).unwrap(),
            "text"
        );
    }

    /// The names in a folder, sorted.
    fn names_in(folder: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(folder)
            .unwrap()
            .map(|f| f.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// The permission bits of a file.
    #[cfg(unix)]
    fn mode_of(path: &Path) -> u32 {
        use std::os::unix::fs::PermissionsExt;
        std::fs::metadata(path).unwrap().permissions().mode() & PERMISSION_BITS
    }

    /// The read, write and execute bits of everyone (no file type, no setuid).
    #[cfg(unix)]
    const PERMISSION_BITS: u32 = 0o777;

    /// Products are for other accounts to read: a product file gets the mode any file the
    /// process creates gets (0644 under a umask of 0022), not a temporary file's 0600.
    /// The expectation is a plain `File::create` beside it, not the umask itself, which
    /// is the whole process's and is not changed here (the tests run on threads).
    #[cfg(unix)]
    #[test]
    fn a_product_gets_the_mode_of_a_file_the_process_creates() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("products");
        let folder = root.join("SCD1");
        std::fs::create_dir_all(&folder).unwrap();
        let plain = folder.join("plain");
        std::fs::File::create(&plain).unwrap();
        let expected = mode_of(&plain);
        let dated =
            write_product_files(&root, "SCD1", "SCD1_1993-08-05.aem", "aem", "text", true).unwrap();
        assert_eq!(mode_of(&dated), expected, "{:o}", mode_of(&dated));
        assert_eq!(mode_of(&folder.join("latest.aem")), expected);
        // a file replaced in place gets it too
        let again =
            write_product_files(&root, "SCD1", "SCD1_1993-08-05.aem", "aem", "new", true).unwrap();
        assert_eq!(mode_of(&again), expected);
    }

    /// A night's products written again without an ACM (another model) remove the ACM an
    /// earlier run of that night wrote, and only it: another night's ACM, another
    /// satellite's and a file of another name stay, and the newest night's `latest.acm`
    /// stays beside the newest night's files when the night is an earlier one.
    #[test]
    fn a_night_written_again_without_an_acm_removes_that_nights_dated_acm() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("products");
        let folder = root.join("SCD1");
        std::fs::create_dir_all(&folder).unwrap();
        let night = NaiveDate::from_ymd_opt(1993, 8, 5).unwrap();
        let with_acm = [
            ("aem", "SCD1_1993-08-05.aem", "filter aem"),
            ("csv", "SCD1_1993-08-05.csv", "filter csv"),
            ("acm", "SCD1_1993-08-05.acm", "filter acm"),
        ];
        let held = lock_satellite_folder(&root, "SCD1").unwrap();
        held.write_night(night, &with_acm, false, &PRODUCT_FORMATS)
            .unwrap();
        for kept in [
            "SCD1_1993-08-04.acm",
            "SCD2_1993-08-05.acm",
            "SCD1_1993-08-05.acm.orig",
            "latest.acm",
        ] {
            std::fs::write(folder.join(kept), "kept").unwrap();
        }
        let without = [
            ("aem", "SCD1_1993-08-05.aem", "trend aem"),
            ("csv", "SCD1_1993-08-05.csv", "trend csv"),
        ];
        held.write_night(night, &without, false, &PRODUCT_FORMATS)
            .unwrap();
        assert_eq!(
            names_in(&folder),
            [
                "SCD1_1993-08-04.acm",
                "SCD1_1993-08-05.acm.orig",
                "SCD1_1993-08-05.aem",
                "SCD1_1993-08-05.csv",
                "SCD2_1993-08-05.acm",
                "latest.acm",
            ]
        );
        assert_eq!(
            std::fs::read_to_string(folder.join("SCD1_1993-08-05.aem")).unwrap(),
            "trend aem"
        );
        // the newest night: its latest.acm goes too
        held.write_night(night, &without, true, &PRODUCT_FORMATS)
            .unwrap();
        assert!(!folder.join("latest.acm").exists());
        assert!(folder.join("latest.aem").is_file());
    }

    /// A deleted satellite's product files go (its `latest.*` and dated files, a link
    /// but not what it points at), other files stay, and a satellite without a folder
    /// gets none.
    #[test]
    fn a_deleted_satellites_product_files_are_removed_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("products");
        let folder = root.join("SCD1");
        std::fs::create_dir_all(&folder).unwrap();
        for name in [
            "SCD1_1993-08-05.aem",
            "SCD1_1993-08-05.csv",
            "SCD1_1993-08-05.acm",
            "SCD1_1993-08-06.aem",
            "latest.aem",
            "latest.csv",
            "latest.acm",
            "notes.txt",
            "latest.txt",
            "SCD1_1993-8-5.aem",
            "SCD10_1993-08-05.aem",
            "SCD1_1993-08-05.aem.orig",
        ] {
            std::fs::write(folder.join(name), "x").unwrap();
        }
        let target = dir.path().join("outside.aem");
        std::fs::write(&target, "outside").unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(&target, folder.join("SCD1_1993-08-07.aem")).unwrap();
        let removed = remove_satellite_products(&root, "SCD1").unwrap();
        assert!(removed.contains(&"latest.acm".to_owned()), "{removed:?}");
        assert_eq!(
            names_in(&folder),
            [
                "SCD10_1993-08-05.aem",
                "SCD1_1993-08-05.aem.orig",
                "SCD1_1993-8-5.aem",
                "latest.txt",
                "notes.txt",
            ]
        );
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "outside");
        assert_eq!(
            remove_satellite_products(&root, "SCD2").unwrap(),
            Vec::<String>::new()
        );
        assert!(!root.join("SCD2").exists());
    }

    /// A writer holding a satellite's folder keeps another out until it lets go.
    #[test]
    fn one_writer_at_a_time_holds_a_satellite_folder() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().to_path_buf();
        let held = lock_satellite_folder(&root, "SCD1").unwrap();
        let (done_tx, done_rx) = std::sync::mpsc::channel();
        let other = {
            let root = root.clone();
            std::thread::spawn(move || {
                let folder = lock_satellite_folder(&root, "SCD1").unwrap();
                folder.write("SCD1_1993-08-05.aem", "text").unwrap();
                done_tx.send(()).unwrap();
            })
        };
        assert!(
            done_rx.recv_timeout(HELD_FOR).is_err(),
            "wrote while the folder was held"
        );
        drop(held);
        other.join().unwrap();
        assert!(root.join("SCD1/SCD1_1993-08-05.aem").is_file());
    }

    /// How long the second writer is seen waiting.
    const HELD_FOR: std::time::Duration = std::time::Duration::from_millis(300);

    #[cfg(unix)]
    #[test]
    fn a_symlinked_satellite_folder_pointing_outside_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("products");
        let elsewhere = dir.path().join("elsewhere");
        std::fs::create_dir_all(&root).unwrap();
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::os::unix::fs::symlink(&elsewhere, root.join("SCD1")).unwrap();
        let err = write_product_files(&root, "SCD1", "SCD1_1993-08-05.aem", "aem", "t", true)
            .unwrap_err();
        assert!(
            matches!(err, ProductFileError::OutsideProductsDir { .. }),
            "{err}"
        );
        assert!(std::fs::read_dir(&elsewhere).unwrap().next().is_none());
    }

    /// A dated product of a later night is seen; one of the same or an earlier night, a
    /// `latest.*`, another satellite's or another format's file is not.
    #[test]
    fn a_later_nights_dated_product_is_seen_in_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("products");
        let folder = lock_satellite_folder(&root, "SCD1").unwrap();
        let d = |s: &str| NaiveDate::parse_from_str(s, "%Y-%m-%d").unwrap();
        for name in [
            "SCD1_1993-08-05.aem",
            "latest.aem",
            "SCD1X_1993-08-20.aem",
            "SCD1_1993-08-20.txt",
            "SCD1_1993-08-20.aem.bak",
        ] {
            std::fs::write(root.join("SCD1").join(name), "t").unwrap();
        }
        for (night, later) in [
            ("1993-08-04", true),
            ("1993-08-05", false),
            ("1993-08-06", false),
        ] {
            assert_eq!(
                folder
                    .later_night_written(d(night), &PRODUCT_FORMATS)
                    .unwrap(),
                later,
                "{night}"
            );
        }
    }
}
