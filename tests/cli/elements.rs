//! `spinaxis elements import|list` on a database: a satellite's two-line element sets
//! from a file, counted as the store took them.

use std::path::PathBuf;

use crate::records::database;
use crate::support::bin::{spinaxis, stdout};
use crate::support::server::temp_db;

/// README's walk-through file: two sets of one object (12 February and 12 March 2002).
fn mysat_tle() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/examples/mysat.tle");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn an_element_file_that_repeats_its_sets_is_taken_once_and_the_import_says_so() {
    let (dir, db) = temp_db();
    database(&db, Some("MYSAT"));
    // An archive that lists each set twice, as catalogue dumps do.
    let file = dir.path().join("mysat-twice.tle");
    std::fs::write(&file, format!("{0}{0}", mysat_tle())).expect("write");
    let db_arg = db.to_str().unwrap();
    let file_arg = file.to_str().unwrap();
    let out = spinaxis(&[
        "elements",
        "import",
        "--satellite",
        "MYSAT",
        file_arg,
        "--db",
        db_arg,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let said = stdout(&out);
    assert!(
        said.contains("4 element set(s)")
            && said.contains("2 new, 0 replaced, 2 repeated in the file (taken once)"),
        "{said}"
    );
    let out = spinaxis(&["elements", "list", "--satellite", "MYSAT", "--db", db_arg]);
    assert!(out.status.success());
    // The header and one line per stored set.
    assert_eq!(stdout(&out).lines().count(), 3, "{}", stdout(&out));
}
