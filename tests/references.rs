//! Every `ERRATA n` cited anywhere in the repository (code, tests, benches, docs, data,
//! README, scripts, dashboard) resolves to an entry `### ERRATA n` of docs/references.md,
//! the project's numbered list of the slips found in the two source reports.
//!
//! Citations are read as the code writes them: `ERRATA 12`, `ERRATA 5–6` (a range),
//! `ERRATA 10, 13, 14` and `ERRATA 6 and 16` (lists), `ERRATA item 15`.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Where citations are looked for, relative to the crate root.
const CITING_PATHS: [&str; 10] = [
    "src",
    "tests",
    "benches",
    "docs",
    "data",
    "scripts",
    "static",
    "README.md",
    "Cargo.toml",
    "Dockerfile",
];

/// Directories never scanned: third-party code and installed packages.
const SKIPPED_DIRS: [&str; 3] = ["node_modules", "vendor", "target"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn text_files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if SKIPPED_DIRS.contains(&name) {
            return;
        }
        let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
            .unwrap_or_else(|e| panic!("cannot list {}: {e}", path.display()))
            .map(|e| e.expect("directory entry").path())
            .collect();
        entries.sort();
        for entry in entries {
            text_files(&entry, out);
        }
    } else if path.is_file() {
        out.push(path.to_path_buf());
    }
}

/// The entry numbers cited in `text`: every `ERRATA` followed (after optional `item`,
/// `items` or `.md items`) by numbers joined with `,`, `and`, `–` or `-`, ranges expanded.
fn cited_numbers(text: &str) -> Vec<u32> {
    let mut found = Vec::new();
    for (at, _) in text.match_indices("ERRATA") {
        let mut rest = &text[at + "ERRATA".len()..];
        for prefix in [".md items", ".md item", " items", " item"] {
            if let Some(r) = rest.strip_prefix(prefix) {
                rest = r;
                break;
            }
        }
        let mut previous: Option<u32> = None;
        let mut range_open = false;
        loop {
            let trimmed = rest.trim_start_matches(' ');
            let digits: String = trimmed.chars().take_while(char::is_ascii_digit).collect();
            if digits.is_empty() {
                break;
            }
            let n: u32 = digits.parse().expect("digits");
            if range_open {
                let start = previous.expect("range start");
                found.extend(start + 1..=n);
            } else {
                found.push(n);
            }
            previous = Some(n);
            rest = &trimmed[digits.len()..];
            range_open = false;
            if let Some(r) = rest.strip_prefix('–').or_else(|| rest.strip_prefix('-')) {
                range_open = true;
                rest = r;
            } else if let Some(r) = rest
                .strip_prefix(", ")
                .or_else(|| rest.strip_prefix(" and "))
            {
                rest = r;
            } else {
                break;
            }
        }
    }
    found
}

/// The entry numbers defined by `### ERRATA n` headings.
fn defined_numbers(references: &str) -> Vec<u32> {
    references
        .lines()
        .filter_map(|line| line.strip_prefix("### ERRATA "))
        .map(|rest| {
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            digits
                .parse()
                .unwrap_or_else(|_| panic!("heading without a number: ### ERRATA {rest}"))
        })
        .collect()
}

#[test]
fn citation_parser_reads_single_numbers_ranges_and_lists() {
    assert_eq!(cited_numbers("(seed 000 ERRATA 6)."), vec![6]);
    assert_eq!(cited_numbers("ERRATA 5–6; ERRATA 3-4"), vec![5, 6, 3, 4]);
    assert_eq!(cited_numbers("with ERRATA 10, 13, 14."), vec![10, 13, 14]);
    assert_eq!(cited_numbers("ERRATA 6 and 16"), vec![6, 16]);
    assert_eq!(cited_numbers("ERRATA item 15"), vec![15]);
    assert_eq!(cited_numbers("`ERRATA.md` items 1–8"), Vec::<u32>::new());
    assert_eq!(cited_numbers("ERRATA.md items 1–3"), vec![1, 2, 3]);
    assert_eq!(cited_numbers(r#"ERRATA "Facts""#), Vec::<u32>::new());
    assert_eq!(cited_numbers("ERRATA 12: the form"), vec![12]);
}

#[test]
fn every_cited_errata_entry_exists_in_docs_references() {
    let references_path = root().join("docs/references.md");
    let references = std::fs::read_to_string(&references_path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", references_path.display()));
    let defined = defined_numbers(&references);
    let defined_set: BTreeSet<u32> = defined.iter().copied().collect();
    assert_eq!(
        defined_set.len(),
        defined.len(),
        "an ERRATA entry is defined twice: {defined:?}"
    );
    let expected: Vec<u32> = (1..=defined.len() as u32).collect();
    assert_eq!(
        defined, expected,
        "ERRATA entries must be numbered 1, 2, 3, … in order"
    );

    let mut files = Vec::new();
    for path in CITING_PATHS {
        text_files(&root().join(path), &mut files);
    }
    let mut citations = 0_usize;
    let mut missing = Vec::new();
    for file in &files {
        let Ok(text) = std::fs::read_to_string(file) else {
            continue; // not UTF-8 text (images, fonts)
        };
        for (line_no, line) in text.lines().enumerate() {
            for n in cited_numbers(line) {
                citations += 1;
                if !defined_set.contains(&n) {
                    let shown = file.strip_prefix(root()).unwrap_or(file).display();
                    missing.push(format!("{shown}:{}: ERRATA {n}", line_no + 1));
                }
            }
        }
    }
    // The code cites the list about two hundred times: finding (almost) none would mean
    // this test reads the wrong place, not that all is well.
    assert!(
        citations > 100,
        "only {citations} ERRATA citations found under {}",
        root().display()
    );
    assert!(
        missing.is_empty(),
        "ERRATA entries cited but not in docs/references.md:\n{}",
        missing.join("\n")
    );
}
