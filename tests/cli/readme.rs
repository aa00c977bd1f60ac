//! The commands README.md and docs/*.md show a user, checked against the binary and the
//! repository, so that the documents and the code cannot drift apart:
//!
//! - every `spinaxis SUBCOMMAND …` (or `cargo run … -- SUBCOMMAND …`) invocation names
//!   only flags that `spinaxis SUBCOMMAND --help` lists, and only values its "possible
//!   values" list for flags that have such a list;
//! - every row of a flag table (`| \`--flag\` | \`SPINAXIS_…\` | …`) names a flag of
//!   `spinaxis serve` with that environment variable (and of `spinaxis nightly` too in the
//!   table of the nightly flags, unless the row says it is for `serve` only);
//! - every `cargo test … --test NAME [FILTER]` and `cargo bench --bench NAME` names a test
//!   or bench target that exists, and its filter names a test function or module in it;
//! - every `METHOD /path` the documents name is an operation of the OpenAPI document;
//! - every environment variable of the project the documents name (`SPINAXIS_…`,
//!   `SCHEMATHESIS_…`, `FUZZ_…`) is read somewhere in the code, tests or scripts.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::support::bin::spinaxis;

/// The subcommands of `spinaxis`, and the nested ones of those that have them.
const SUBCOMMANDS: [(&str, &[&str]); 10] = [
    ("predict", &[]),
    ("simulate", &[]),
    ("evaluate", &[]),
    ("serve", &[]),
    ("nightly", &[]),
    ("token", &["create", "revoke", "list"]),
    ("db", &["check", "backup"]),
    ("elements", &["import", "list", "delete"]),
    ("space-weather", &["import"]),
    ("records", &["import", "list"]),
];

/// Where an invocation's arguments end on a line: the end of a code span, a shell pipe,
/// redirection, list or comment, or the end of a command substitution.
const TERMINATORS: [&str; 9] = ["`", " | ", " > ", " >> ", " 2>", " && ", ";", " #", ")"];

/// The README and docs name far more invocations than this; finding fewer would mean the
/// extraction reads the wrong text, not that all is well.
const MIN_INVOCATIONS: usize = 40;
const MIN_FLAG_TABLE_ROWS: usize = 15;
const MIN_CARGO_COMMANDS: usize = 10;
/// A code span of the prose wraps over at most this many lines.
const MAX_SPAN_LINES: usize = 4;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// README.md and every docs/*.md, as (shown name, text).
fn documents() -> Vec<(String, String)> {
    let mut paths = vec![repo().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(repo().join("docs"))
        .expect("docs/ is listed")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    paths.extend(docs);
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p)
                .unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()));
            let shown = p.strip_prefix(repo()).unwrap_or(&p).display().to_string();
            (shown, text)
        })
        .collect()
}

/// The document's lines with shell continuations (a trailing `\`) joined, and in prose a
/// code span that the text wraps over lines, each with the number of its first line.
fn logical_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut pending: Option<(usize, String)> = None;
    let mut fenced = false;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            if let Some(p) = pending.take() {
                out.push(p);
            }
            out.push((i + 1, line.to_owned()));
            continue;
        }
        let (start, mut joined) = pending.take().unwrap_or((i + 1, String::new()));
        let trimmed_end = line.trim_end();
        if let Some(head) = trimmed_end.strip_suffix('\\')
            && !head.ends_with('\\')
        {
            joined.push_str(head);
            joined.push(' ');
            pending = Some((start, joined));
            continue;
        }
        joined.push_str(line);
        let open_span = !fenced && joined.matches('`').count() % 2 == 1;
        if open_span && i + 1 - start < MAX_SPAN_LINES {
            joined.push(' ');
            pending = Some((start, joined));
            continue;
        }
        out.push((start, joined));
    }
    if let Some(p) = pending {
        out.push(p);
    }
    out
}

/// One `spinaxis` invocation shown in a document.
#[derive(Debug)]
struct Invocation {
    place: String,
    /// The subcommand paths the invocation stands for (`token create|revoke|list` is three).
    paths: Vec<Vec<&'static str>>,
    /// The arguments after the subcommand path, up to the end of the command.
    args: String,
}

fn subcommand(word: &str) -> Option<(&'static str, &'static [&'static str])> {
    SUBCOMMANDS.iter().copied().find(|(name, _)| *name == word)
}

/// The text after `at` up to the first terminator.
fn command_text(rest: &str) -> &str {
    let end = TERMINATORS
        .iter()
        .filter_map(|t| rest.find(t))
        .min()
        .unwrap_or(rest.len());
    let text = &rest[..end];
    text.strip_suffix(" &").unwrap_or(text)
}

/// Every invocation on one logical line.
fn invocations_in(place: &str, line: &str) -> Vec<Invocation> {
    // In Markdown tables `\|` is an alternation inside a code span.
    let line = line.replace("\\|", "|");
    let mut starts = Vec::new();
    for (at, _) in line.match_indices("spinaxis ") {
        let before = line[..at].chars().next_back();
        if before.is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == '-' || c == ':')) {
            starts.push(at + "spinaxis ".len());
        }
    }
    for (at, _) in line.match_indices("cargo run") {
        if let Some(sep) = line[at..].find(" -- ") {
            starts.push(at + sep + " -- ".len());
        }
    }
    let mut found = Vec::new();
    for start in starts {
        let rest = command_text(&line[start..]);
        let mut words = rest.split_whitespace();
        let Some((name, nested)) = words.next().and_then(subcommand) else {
            continue;
        };
        let mut args_from = rest.find(name).expect("the name is in the text") + name.len();
        let mut paths = vec![vec![name]];
        if let Some(next) = words.next() {
            let alternatives: Vec<&'static str> = next
                .split('|')
                .filter_map(|w| nested.iter().copied().find(|n| *n == w))
                .collect();
            if !alternatives.is_empty() && alternatives.len() == next.split('|').count() {
                paths = alternatives.iter().map(|n| vec![name, *n]).collect();
                args_from = rest[args_from..]
                    .find(next)
                    .map(|i| args_from + i + next.len())
                    .expect("the word is in the text");
            }
        }
        found.push(Invocation {
            place: place.to_owned(),
            paths,
            args: rest[args_from..].to_owned(),
        });
    }
    found
}

/// A subcommand's `--help`: each flag with the possible values its section lists.
#[derive(Debug, Default)]
struct Help {
    /// flag name (without `--`) → its section of the help text.
    sections: BTreeMap<String, String>,
}

impl Help {
    fn of(path: &[&str]) -> Help {
        let mut args: Vec<&str> = path.to_vec();
        args.push("--help");
        let out = spinaxis(&args);
        assert!(
            out.status.success(),
            "spinaxis {} --help fails",
            path.join(" ")
        );
        let text = String::from_utf8(out.stdout).expect("UTF-8 help");
        let mut sections = BTreeMap::new();
        let mut current: Option<(String, String)> = None;
        for line in text.lines() {
            let trimmed = line.trim_start();
            let opens = trimmed.starts_with('-') && line.len() - trimmed.len() <= 6;
            if opens {
                if let Some((name, body)) = current.take() {
                    sections.insert(name, body);
                }
                if let Some(at) = trimmed.find("--") {
                    let name: String = trimmed[at + 2..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                        .collect();
                    current = Some((name, String::new()));
                }
            }
            if let Some((_, body)) = current.as_mut() {
                body.push_str(line);
                body.push('\n');
            }
        }
        if let Some((name, body)) = current.take() {
            sections.insert(name, body);
        }
        Help { sections }
    }

    fn has_flag(&self, flag: &str) -> bool {
        self.sections.contains_key(flag)
    }

    /// The possible values of a flag, when its help lists them.
    fn values(&self, flag: &str) -> Option<Vec<String>> {
        let section = self.sections.get(flag)?;
        if let Some(at) = section.find("[possible values: ") {
            let list = &section[at + "[possible values: ".len()..];
            let list = &list[..list.find(']').unwrap_or(list.len())];
            return Some(list.split(", ").map(str::to_owned).collect());
        }
        if !section.contains("Possible values:") {
            return None;
        }
        Some(
            section
                .lines()
                .filter_map(|l| l.trim_start().strip_prefix("- "))
                .filter_map(|l| l.split_once(':').map(|(v, _)| v.trim().to_owned()))
                .collect(),
        )
    }
}

/// The flags an invocation names, each with the value word after it (if any).
fn flags_of(args: &str) -> Vec<(String, Option<String>)> {
    let words: Vec<&str> = args.split_whitespace().collect();
    let mut out = Vec::new();
    for (i, word) in words.iter().enumerate() {
        let word = word.trim_start_matches('[');
        let Some(after) = word.strip_prefix("--") else {
            continue;
        };
        let name: String = after
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
            .collect();
        if name.is_empty() {
            continue;
        }
        let value = if after.len() > name.len() {
            after[name.len()..].strip_prefix('=').map(str::to_owned)
        } else {
            words.get(i + 1).map(|w| (*w).to_owned())
        };
        out.push((name, value));
    }
    out
}

/// The alternatives of a value word that look like literal values (`daily-update|no-update`),
/// not placeholders (`PATH`, `FILE.csv`, `…`, `$T`).
fn literal_values(word: &str) -> Vec<String> {
    let word = word.trim_end_matches([']', ',', '.']);
    let literal = |w: &str| {
        !w.is_empty()
            && w.chars().next().is_some_and(|c| c.is_ascii_lowercase())
            && w.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
    };
    let parts: Vec<&str> = word.split('|').filter(|w| *w != "…").collect();
    if parts.iter().all(|w| literal(w)) {
        parts.into_iter().map(str::to_owned).collect()
    } else {
        Vec::new()
    }
}

#[test]
fn every_documented_invocation_names_flags_and_values_the_binary_has() {
    let mut helps: BTreeMap<Vec<&str>, Help> = BTreeMap::new();
    let mut problems = Vec::new();
    let mut count = 0_usize;
    for (name, text) in documents() {
        for (line_no, line) in logical_lines(&text) {
            let place = format!("{name}:{line_no}");
            for inv in invocations_in(&place, &line) {
                count += 1;
                for path in &inv.paths {
                    let help = helps.entry(path.clone()).or_insert_with(|| Help::of(path));
                    for (flag, value) in flags_of(&inv.args) {
                        if !help.has_flag(&flag) {
                            problems.push(format!(
                                "{}: `spinaxis {}` has no --{flag}",
                                inv.place,
                                path.join(" ")
                            ));
                            continue;
                        }
                        let (Some(allowed), Some(value)) = (help.values(&flag), value) else {
                            continue;
                        };
                        for v in literal_values(&value) {
                            if !allowed.contains(&v) {
                                problems.push(format!(
                                    "{}: `spinaxis {} --{flag}` has no value {v:?} (it takes {})",
                                    inv.place,
                                    path.join(" "),
                                    allowed.join(", ")
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(
        count >= MIN_INVOCATIONS,
        "only {count} spinaxis invocations found in README.md and docs/"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The backticked cells of a Markdown table row.
fn code_cells(row: &str) -> Vec<String> {
    row.split('|')
        .map(str::trim)
        .filter_map(|c| c.strip_prefix('`').and_then(|c| c.strip_suffix('`')))
        .map(str::to_owned)
        .collect()
}

#[test]
fn every_flag_table_row_names_a_flag_and_variable_of_serve_and_nightly() {
    let readme = std::fs::read_to_string(repo().join("README.md")).expect("README.md");
    let serve = Help::of(&["serve"]);
    let nightly = Help::of(&["nightly"]);
    let mut problems = Vec::new();
    let mut rows = 0_usize;
    let mut nightly_table = false;
    for (i, line) in readme.lines().enumerate() {
        if !line.starts_with('|') {
            nightly_table = false;
            continue;
        }
        if line.starts_with("| flag") {
            nightly_table = line.contains("`nightly`");
            continue;
        }
        let cells = code_cells(line);
        let [flag_cell, variable, ..] = cells.as_slice() else {
            continue;
        };
        let Some(flag) = flag_cell
            .strip_prefix("--")
            .and_then(|f| f.split_whitespace().next())
        else {
            continue;
        };
        if !variable.starts_with("SPINAXIS_") {
            continue;
        }
        rows += 1;
        let mut helps = vec![("serve", &serve)];
        if nightly_table && !line.contains("(`serve` only)") {
            helps.push(("nightly", &nightly));
        }
        for (name, help) in helps {
            match help.sections.get(flag) {
                None => problems.push(format!(
                    "README.md:{}: `spinaxis {name}` has no --{flag}",
                    i + 1
                )),
                Some(section) if !section.contains(&format!("[env: {variable}=")) => {
                    problems.push(format!(
                        "README.md:{}: `spinaxis {name} --{flag}` does not read {variable}",
                        i + 1
                    ))
                }
                Some(_) => {}
            }
        }
    }
    assert!(
        rows >= MIN_FLAG_TABLE_ROWS,
        "only {rows} flag table rows found in README.md"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The Rust sources of a test, bench or the library target.
fn target_sources(kind: &str, name: &str) -> Option<Vec<PathBuf>> {
    let root = repo();
    let (file, dir) = match kind {
        "--test" => (
            root.join(format!("tests/{name}.rs")),
            root.join(format!("tests/{name}")),
        ),
        "--bench" => (
            root.join(format!("benches/{name}.rs")),
            root.join(format!("benches/{name}")),
        ),
        _ => (root.join("src/lib.rs"), root.join("src")),
    };
    let mut files = Vec::new();
    if dir.join("main.rs").is_file() || (kind == "--lib" && dir.is_dir()) {
        rust_files(&dir, &mut files);
    } else if file.is_file() {
        files.push(file);
        // A single-file target may include modules of the shared support folder.
        rust_files(&root.join("tests/support"), &mut files);
    } else {
        return None;
    }
    Some(files)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn every_documented_cargo_test_and_bench_names_an_existing_target_and_test() {
    let mut problems = Vec::new();
    let mut count = 0_usize;
    for (name, text) in documents() {
        for (line_no, line) in logical_lines(&text) {
            for (at, _) in line
                .match_indices("cargo test")
                .chain(line.match_indices("cargo bench"))
            {
                let rest = command_text(&line[at..]);
                let words: Vec<&str> = rest.split_whitespace().collect();
                let Some(k) = words
                    .iter()
                    .position(|w| *w == "--test" || *w == "--bench" || *w == "--lib")
                else {
                    continue;
                };
                let kind = words[k];
                let (target, filter_at) = if kind == "--lib" {
                    ("lib", k + 1)
                } else {
                    let Some(target) = words.get(k + 1) else {
                        continue; // "`cargo test --test NAME`" written as a pattern
                    };
                    (*target, k + 2)
                };
                if target.chars().any(|c| c.is_ascii_uppercase()) {
                    continue; // a placeholder (NAME)
                }
                count += 1;
                let place = format!("{name}:{line_no}");
                let Some(files) = target_sources(kind, target) else {
                    problems.push(format!("{place}: no {kind} target {target}"));
                    continue;
                };
                let Some(filter) = words
                    .get(filter_at)
                    .filter(|w| !w.starts_with('-') && !w.starts_with('#'))
                else {
                    continue;
                };
                let last = filter.rsplit("::").next().unwrap_or(filter);
                let named = files.iter().any(|f| {
                    let stem = f.file_stem().and_then(|s| s.to_str()).unwrap_or("");
                    let text = std::fs::read_to_string(f).unwrap_or_default();
                    stem == last
                        || text.contains(&format!("fn {last}"))
                        || text.contains(&format!("mod {last}"))
                });
                if !named {
                    problems.push(format!(
                        "{place}: {kind} {target} has no test or module matching {filter}"
                    ));
                }
            }
        }
    }
    assert!(
        count >= MIN_CARGO_COMMANDS,
        "only {count} cargo test/bench commands found in README.md and docs/"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

const HTTP_METHODS: [&str; 4] = ["GET", "POST", "PUT", "DELETE"];

/// The (method, path) pairs named in `text`: `GET /api/v1/x`, `GET/PUT/DELETE /api/v1/y`,
/// `POST /api/v1/z[?on_conflict=replace]`; the query and any `[…]` suffix are dropped.
fn endpoints_in(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (at, _) in text.match_indices(" /") {
        let head = &text[..at];
        let methods_word: String = head
            .chars()
            .rev()
            .take_while(|c| c.is_ascii_uppercase() || *c == '/')
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        let methods: Vec<&str> = methods_word.split('/').collect();
        if methods_word.is_empty() || !methods.iter().all(|m| HTTP_METHODS.contains(m)) {
            continue;
        }
        let path: String = text[at + 1..]
            .chars()
            .take_while(|c| !c.is_whitespace() && !"`?[),;".contains(*c))
            .collect();
        let path = path.trim_end_matches('.').to_owned();
        for m in methods {
            out.push((m.to_owned(), path.clone()));
        }
    }
    out
}

/// Whether a documented path matches a path template of the OpenAPI document.
fn path_matches(template: &str, path: &str) -> bool {
    let t: Vec<&str> = template.split('/').collect();
    let p: Vec<&str> = path.split('/').collect();
    t.len() == p.len()
        && t.iter()
            .zip(&p)
            .all(|(t, p)| t == p || (t.starts_with('{') && t.ends_with('}')))
}

#[test]
fn every_documented_endpoint_is_an_operation_of_the_openapi_document() {
    let doc = serde_json::to_value(spinaxis::api::openapi()).expect("the document serialises");
    let paths = doc["paths"].as_object().expect("paths");
    let mut count = 0_usize;
    let mut problems = Vec::new();
    for (name, text) in documents() {
        for (line_no, line) in logical_lines(&text) {
            for (method, path) in endpoints_in(&line) {
                count += 1;
                let operation = paths
                    .iter()
                    .filter(|(template, _)| path_matches(template, &path))
                    .find(|(_, item)| item.get(method.to_lowercase()).is_some());
                if operation.is_none() {
                    problems.push(format!("{name}:{line_no}: {method} {path}"));
                }
            }
        }
    }
    assert!(
        count >= 30,
        "only {count} endpoints found in README.md and docs/"
    );
    assert!(
        problems.is_empty(),
        "endpoints the OpenAPI document does not have:\n{}",
        problems.join("\n")
    );
}

/// The prefixes of the project's own environment variables.
const VARIABLE_PREFIXES: [&str; 3] = ["SPINAXIS_", "SCHEMATHESIS_", "FUZZ_"];
/// Where the variables are read.
const READING_PATHS: [&str; 6] = ["src", "tests", "benches", "scripts", "fuzz", "Dockerfile"];

/// The project's environment variables named in `text`.
fn variables_in(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for prefix in VARIABLE_PREFIXES {
        for (at, _) in text.match_indices(prefix) {
            let before = text[..at].chars().next_back();
            if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
                continue;
            }
            let name: String = text[at..]
                .chars()
                .take_while(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if name.len() > prefix.len() && !name.ends_with('_') {
                out.push(name);
            }
        }
    }
    out
}

#[test]
fn every_documented_environment_variable_is_read_somewhere() {
    let mut sources = String::new();
    let mut files = Vec::new();
    for path in READING_PATHS {
        let p = repo().join(path);
        if p.is_file() {
            files.push(p);
        } else {
            all_files(&p, &mut files);
        }
    }
    // This file names variables in its own examples; they do not count as read.
    let this_file = repo().join(file!());
    for f in files.into_iter().filter(|f| *f != this_file) {
        if let Ok(text) = std::fs::read_to_string(&f) {
            sources.push_str(&text);
        }
    }
    let mut count = 0_usize;
    let mut unread = Vec::new();
    for (name, text) in documents() {
        for (i, line) in text.lines().enumerate() {
            for variable in variables_in(line) {
                count += 1;
                if !sources.contains(&variable) {
                    unread.push(format!("{name}:{}: {variable}", i + 1));
                }
            }
        }
    }
    assert!(
        count >= 20,
        "only {count} environment variables found in the documents"
    );
    assert!(
        unread.is_empty(),
        "documented but never read:\n{}",
        unread.join("\n")
    );
}

fn all_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries {
        let path = entry.expect("directory entry").path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() && !matches!(name, "node_modules" | "target" | "vendor") {
            all_files(&path, out);
        } else if path.is_file() {
            out.push(path);
        }
    }
}

#[test]
fn invocation_extraction_reads_tables_blocks_and_substitutions() {
    let e =
        endpoints_in("| `GET/PUT/DELETE /api/v1/satellites/{name}` | x; `POST /api/v1/r[?a=b]`.");
    let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
        v.iter()
            .map(|(m, p)| ((*m).to_owned(), (*p).to_owned()))
            .collect()
    };
    assert_eq!(
        e,
        pairs(&[
            ("GET", "/api/v1/satellites/{name}"),
            ("PUT", "/api/v1/satellites/{name}"),
            ("DELETE", "/api/v1/satellites/{name}"),
            ("POST", "/api/v1/r"),
        ])
    );
    assert!(path_matches("/api/v1/jobs/{id}", "/api/v1/jobs/1f0c…-1"));
    assert!(!path_matches("/api/v1/jobs/{id}", "/api/v1/jobs"));
    assert_eq!(
        variables_in("`SPINAXIS_DB`, SCHEMATHESIS_SEED=7 and SPINAXIS_… or MY_SPINAXIS_X"),
        vec!["SPINAXIS_DB".to_owned(), "SCHEMATHESIS_SEED".to_owned()]
    );
    let inv = invocations_in(
        "t",
        "| `spinaxis predict --mode daily-update\\|no-update [--model seed001]` | x |",
    );
    assert_eq!(inv.len(), 1);
    assert_eq!(inv[0].paths, vec![vec!["predict"]]);
    assert_eq!(
        flags_of(&inv[0].args),
        vec![
            ("mode".to_owned(), Some("daily-update|no-update".to_owned())),
            ("model".to_owned(), Some("seed001]".to_owned())),
        ]
    );
    let inv = invocations_in("t", "T=$(spinaxis token create --name ops --db ops.db)");
    assert_eq!(inv[0].paths, vec![vec!["token", "create"]]);
    assert_eq!(inv[0].args.trim(), "--name ops --db ops.db");
    let inv = invocations_in("t", "| `spinaxis token create\\|revoke\\|list` | tokens |");
    assert_eq!(inv[0].paths.len(), 3);
    let inv = invocations_in("t", "cargo run --release -- serve --db x.db   # comment");
    assert_eq!(inv[0].paths, vec![vec!["serve"]]);
    assert_eq!(inv[0].args.trim(), "--db x.db");
    assert!(invocations_in("t", "`spinaxis::domain::FIRST_YEAR`").is_empty());
    assert!(invocations_in("t", "spinaxis keeps the records").is_empty());
    assert_eq!(
        literal_values("combined|filter|…"),
        vec!["combined".to_owned(), "filter".to_owned()]
    );
    assert!(literal_values("FILE.csv").is_empty());
    let joined = logical_lines("a \\\n  b\nc");
    assert_eq!(joined, vec![(1, "a    b".to_owned()), (3, "c".to_owned())]);
    let joined = logical_lines("see (`cargo bench\n--bench x`) here\n```sh\nz\n```");
    assert_eq!(
        joined[0],
        (1, "see (`cargo bench --bench x`) here".to_owned())
    );
    assert_eq!(joined.len(), 4);
}
