//! Every `ERRATA n` cited anywhere in the repository (code, tests, benches, docs, data,
//! README, scripts, dashboard) resolves to an entry `### ERRATA n` of docs/references.md,
//! the project's numbered list of the slips found in the two source reports.
//!
//! Citations are read as the code writes them: `ERRATA 12`, `ERRATA 5–6` (a range),
//! `ERRATA 10, 13, 14` and `ERRATA 6 and 16` (lists), `ERRATA item 15`.
//!
//! Likewise every source cited by author and year (`Wertz 1978`, `Alken et al. 2021`,
//! `Montenbruck & Gill 2000`) has an entry under "Other sources" of docs/references.md
//! naming that author and year, and every repository path that README.md, docs/*.md and
//! data/SOURCES.md name in a code span (`src/physics/igrf.rs`, `tests/validation/`) exists,
//! as does every file and heading their Markdown links point to, and every test, function
//! or field they name in a code span (a snake_case name of four words or more, such as
//! `errata6_negative_coefficient_is_rejected_unless_allowed`) is a word of the code.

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

/// Capitalised words that precede a year without being an author: months, sentence
/// starts and place names of the code's prose.
const NOT_AUTHORS: [&str; 33] = [
    "January",
    "February",
    "March",
    "April",
    "May",
    "June",
    "July",
    "August",
    "September",
    "October",
    "November",
    "December",
    "Jan",
    "Feb",
    "Mar",
    "Apr",
    "Jun",
    "Jul",
    "Aug",
    "Sep",
    "Sept",
    "Oct",
    "Nov",
    "Dec",
    "The",
    "For",
    "Outside",
    "Epochs",
    "Between",
    "Campos",
    "Since",
    "From",
    "Until",
];

/// The (author, year) pairs cited in `text`: a year 1900–2039 after a capitalised word,
/// optionally followed by `et al.`; with `A & B YEAR` or `A, B & C YEAR` the word before
/// the year is the last author, which the entry names too.
fn author_year_citations(text: &str) -> Vec<(String, String)> {
    let mut found = Vec::new();
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    for (k, &(at, c)) in chars.iter().enumerate() {
        if !c.is_ascii_digit() || (k > 0 && chars[k - 1].1 != ' ') {
            continue;
        }
        let year: String = text[at..]
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        let after = text[at + year.len()..].chars().next();
        if year.len() != 4
            || !(year.starts_with("19") || year.starts_with("20"))
            || year.as_str() > "2039"
            || after.is_some_and(|c| c.is_alphanumeric())
        {
            continue;
        }
        let before = text[..at].trim_end();
        let before = before.strip_suffix("et al.").unwrap_or(before).trim_end();
        let word: String = before
            .chars()
            .rev()
            .take_while(|c| c.is_alphabetic() || *c == '-')
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        let starts_upper = word.chars().next().is_some_and(char::is_uppercase);
        let has_lower = word.chars().any(char::is_lowercase);
        // `July-August 1993`: a range of months is no author either.
        let last_part = word.rsplit('-').next().unwrap_or(&word);
        if word.len() < 2 || !starts_upper || !has_lower || NOT_AUTHORS.contains(&last_part) {
            continue;
        }
        found.push((word, year));
    }
    found
}

#[test]
fn author_year_parser_reads_the_citation_forms() {
    let pairs = |t: &str| author_year_citations(t);
    let p = |a: &str, y: &str| (a.to_owned(), y.to_owned());
    assert_eq!(pairs("(Wertz 1978 eq. 17-45)"), vec![p("Wertz", "1978")]);
    assert_eq!(pairs("Alken et al. 2021, §2"), vec![p("Alken", "2021")]);
    assert_eq!(
        pairs("Bar-Shalom, Li & Kirubarajan 2001 §11.2"),
        vec![p("Kirubarajan", "2001")]
    );
    assert_eq!(pairs("SCD2 on 2002-03-12, in August 1993, 1993.7"), vec![]);
    assert_eq!(
        pairs("IGRF-14 2024; Table 01 1993; July-August 1993"),
        vec![]
    );
}

#[test]
fn every_author_year_citation_has_an_entry_in_docs_references() {
    let references_path = root().join("docs/references.md");
    let references = std::fs::read_to_string(&references_path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", references_path.display()));
    // The entries: each bullet or paragraph of the file, joined over its lines.
    let mut entries: Vec<String> = Vec::new();
    for line in references.lines() {
        let starts_entry = line.starts_with("- ") || line.starts_with('#') || line.is_empty();
        if starts_entry || entries.is_empty() {
            entries.push(String::new());
        }
        let last = entries.last_mut().expect("an entry");
        last.push(' ');
        last.push_str(line.trim());
    }
    let mut files = Vec::new();
    for path in CITING_PATHS {
        text_files(&root().join(path), &mut files);
    }
    let mut citations = 0_usize;
    let mut missing = Vec::new();
    for file in &files {
        let Ok(text) = std::fs::read_to_string(file) else {
            continue;
        };
        for (line_no, line) in text.lines().enumerate() {
            for (author, year) in author_year_citations(line) {
                citations += 1;
                if !entries
                    .iter()
                    .any(|e| e.contains(&author) && e.contains(&year))
                {
                    let shown = file.strip_prefix(root()).unwrap_or(file).display();
                    missing.push(format!("{shown}:{}: {author} {year}", line_no + 1));
                }
            }
        }
    }
    assert!(
        citations > 50,
        "only {citations} author-year citations found under {}",
        root().display()
    );
    assert!(
        missing.is_empty(),
        "sources cited but without an entry in docs/references.md:\n{}",
        missing.join("\n")
    );
}

/// The folders whose paths the documents name.
const PATH_ROOTS: [&str; 9] = [
    "src/",
    "tests/",
    "docs/",
    "data/",
    "scripts/",
    "benches/",
    "static/",
    "migrations/",
    "fuzz/",
];

/// The repository paths named in the code spans of `text`: a span that starts with one of
/// [`PATH_ROOTS`] and is a plain path (no pattern, placeholder or space); a trailing
/// `::item` or `:line` is dropped.
fn named_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, span) in text.split('`').enumerate() {
        if i % 2 == 0 || !PATH_ROOTS.iter().any(|r| span.starts_with(r)) {
            continue;
        }
        if span.contains(|c: char| c.is_whitespace() || "{}*<>…|$".contains(c)) {
            continue;
        }
        let path = span.split("::").next().unwrap_or(span);
        let path = path.split(':').next().unwrap_or(path);
        out.push(path.to_owned());
    }
    out
}

#[test]
fn every_path_the_documents_name_exists() {
    let mut documents = vec![root().join("README.md"), root().join("data/SOURCES.md")];
    let mut docs: Vec<PathBuf> = Vec::new();
    text_files(&root().join("docs"), &mut docs);
    documents.extend(
        docs.into_iter()
            .filter(|p| p.extension().is_some_and(|x| x == "md")),
    );
    let mut named = 0_usize;
    let mut missing = Vec::new();
    for document in &documents {
        let text = std::fs::read_to_string(document)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", document.display()));
        // A code span may wrap over a line break; join the lines of each paragraph.
        for (k, paragraph) in text.split("\n\n").enumerate() {
            for path in named_paths(&paragraph.replace('\n', " ")) {
                named += 1;
                if !root().join(&path).exists() {
                    let shown = document.strip_prefix(root()).unwrap_or(document).display();
                    missing.push(format!("{shown} (paragraph {}): {path}", k + 1));
                }
            }
        }
    }
    assert!(
        named > 100,
        "only {named} repository paths found in the documents"
    );
    assert!(
        missing.is_empty(),
        "paths named in the documents that do not exist:\n{}",
        missing.join("\n")
    );
}

/// The anchor a heading gets (GitHub's rule: lower case, punctuation dropped, spaces to
/// hyphens).
fn heading_anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == '-' || *c == '_' || *c == ' ')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The text of a Markdown document without its fenced code blocks.
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

fn anchors_of(text: &str) -> BTreeSet<String> {
    prose(text)
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| heading_anchor(l.trim_start_matches('#')))
        .collect()
}

#[test]
fn heading_anchors_follow_the_rule() {
    assert_eq!(
        heading_anchor(" Sequential estimator (`filter`, `spinaxis evaluate --model filter`)"),
        "sequential-estimator-filter-spinaxis-evaluate---model-filter"
    );
    assert_eq!(heading_anchor("Set-up"), "set-up");
}

#[test]
fn every_markdown_link_points_to_an_existing_file_and_heading() {
    let mut documents = vec![root().join("README.md"), root().join("data/SOURCES.md")];
    let mut docs: Vec<PathBuf> = Vec::new();
    text_files(&root().join("docs"), &mut docs);
    documents.extend(
        docs.into_iter()
            .filter(|p| p.extension().is_some_and(|x| x == "md")),
    );
    let mut links = 0_usize;
    let mut broken = Vec::new();
    for document in &documents {
        let text = std::fs::read_to_string(document)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", document.display()));
        let shown = document
            .strip_prefix(root())
            .unwrap_or(document)
            .display()
            .to_string();
        let body = prose(&text);
        for (at, _) in body.match_indices("](") {
            let rest = &body[at + 2..];
            let Some(end) = rest.find(')') else { continue };
            let link = &rest[..end];
            if link.starts_with("http") || link.contains(char::is_whitespace) {
                continue;
            }
            links += 1;
            let (path, anchor) = link.split_once('#').unwrap_or((link, ""));
            let target = if path.is_empty() {
                document.clone()
            } else {
                document.parent().expect("a folder").join(path)
            };
            if !target.exists() {
                broken.push(format!("{shown}: {link} (no such file)"));
                continue;
            }
            if !anchor.is_empty() {
                let target_text = std::fs::read_to_string(&target).unwrap_or_default();
                if !anchors_of(&target_text).contains(anchor) {
                    broken.push(format!("{shown}: {link} (no such heading)"));
                }
            }
        }
    }
    assert!(
        links > 10,
        "only {links} Markdown links found in the documents"
    );
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// The snake_case names of four words or more in the code spans of `text`.
fn named_identifiers(text: &str) -> Vec<String> {
    text.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, span)| span)
        .filter(|span| {
            span.split('_').count() >= 4
                && span.starts_with(|c: char| c.is_ascii_lowercase())
                && span
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                && !span.contains("__")
                && !span.ends_with('_')
        })
        .map(str::to_owned)
        .collect()
}

/// Whether `word` occurs in `text` with no identifier character on either side.
fn contains_word(text: &str, word: &str) -> bool {
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    text.match_indices(word).any(|(at, _)| {
        !text[..at].chars().next_back().is_some_and(ident)
            && !text[at + word.len()..].chars().next().is_some_and(ident)
    })
}

#[test]
fn every_test_or_field_the_documents_name_is_in_the_code() {
    let mut code = String::new();
    let mut files = Vec::new();
    for path in [
        "src",
        "tests",
        "benches",
        "fuzz",
        "migrations",
        "static",
        "scripts",
    ] {
        text_files(&root().join(path), &mut files);
    }
    for f in files
        .iter()
        .filter(|f| f.extension().is_some_and(|x| x != "md"))
    {
        if let Ok(text) = std::fs::read_to_string(f) {
            code.push_str(&text);
            code.push('\n');
        }
    }
    let mut documents = vec![root().join("README.md"), root().join("data/SOURCES.md")];
    let mut docs: Vec<PathBuf> = Vec::new();
    text_files(&root().join("docs"), &mut docs);
    documents.extend(
        docs.into_iter()
            .filter(|p| p.extension().is_some_and(|x| x == "md")),
    );
    let mut named = 0_usize;
    let mut missing = Vec::new();
    for document in &documents {
        let text = std::fs::read_to_string(document)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", document.display()));
        let shown = document
            .strip_prefix(root())
            .unwrap_or(document)
            .display()
            .to_string();
        for (k, paragraph) in text.split("\n\n").enumerate() {
            for name in named_identifiers(&paragraph.replace('\n', " ")) {
                named += 1;
                if !contains_word(&code, &name) {
                    missing.push(format!("{shown} (paragraph {}): {name}", k + 1));
                }
            }
        }
    }
    assert!(
        named > 40,
        "only {named} test or field names found in the documents"
    );
    assert!(
        missing.is_empty(),
        "names in the documents that the code does not have:\n{}",
        missing.join("\n")
    );
}
