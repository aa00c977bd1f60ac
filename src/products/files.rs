//! Where the nightly products go on disk: `<products-dir>/<satellite>/<file>` and
//! `<products-dir>/<satellite>/latest.<format>`, nowhere else.
//!
//! The path is built from the satellite's name and then checked, before anything is
//! created or written: every component below the products directory must be a plain name
//! (no `..`, `.`, root or prefix), the satellite's name must match
//! [`crate::domain::SATELLITE_NAME_PATTERN`], and once the satellite's folder exists its
//! real (symlink-resolved) location must still be inside the real products directory.

use std::path::{Component, Path, PathBuf};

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

/// Writes `<products_dir>/<satellite>/<file_name>` and, when `latest`, `<…>/latest.<format>`
/// (the caller's product is the newest night's), each through a temporary file renamed
/// into place (readers never see a half-written product). Returns the dated path.
pub fn write_product_files(
    products_dir: &Path,
    satellite: &str,
    file_name: &str,
    format: &str,
    text: &str,
    latest: bool,
) -> Result<PathBuf, ProductFileError> {
    let dated = product_path(products_dir, satellite, file_name)?;
    let latest_path = product_path(products_dir, satellite, &format!("latest.{format}"))?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ProductFileError::Io { path, source }
    };
    satellite_dir(products_dir, satellite)?;
    let targets: &[&PathBuf] = if latest {
        &[&dated, &latest_path]
    } else {
        &[&dated]
    };
    for target in targets {
        let tmp = target.with_extension(format!("{format}.tmp"));
        std::fs::write(&tmp, text).map_err(io(&tmp))?;
        std::fs::rename(&tmp, target).map_err(io(target))?;
    }
    Ok(dated)
}

/// Creates `<products_dir>/<satellite>` if needed and checks that its real location is
/// inside the real products directory (a symlink planted in the products directory must
/// not redirect writes or removals).
fn satellite_dir(products_dir: &Path, satellite: &str) -> Result<(), ProductFileError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ProductFileError::Io { path, source }
    };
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

/// Removes `<products_dir>/<satellite>/latest.<format>` (none there is fine): the newest
/// night has no product of that format, and the `latest.*` files are one night's set, so
/// an earlier night's must not stay beside them.
pub fn remove_latest_product(
    products_dir: &Path,
    satellite: &str,
    format: &str,
) -> Result<(), ProductFileError> {
    let path = product_path(products_dir, satellite, &format!("latest.{format}"))?;
    satellite_dir(products_dir, satellite)?;
    match std::fs::remove_file(&path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(source) => Err(ProductFileError::Remove { path, source }),
    }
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
}
