//! The layering of `src/`: a module imports only from its own rank or below.
//!
//! | rank | modules |
//! |---|---|
//! | 0 | `physics`, `units` |
//! | 1 | `domain` |
//! | 2 | `bundled`, `input`, `elements`, `space_weather` |
//! | 3 | `estimate` |
//! | 4 | `model` |
//! | 5 | `predict`, `simulation` |
//! | 6 | `evaluate` |
//! | 7 | `rules`, `products` |
//! | 8 | `store` |
//! | 9 | `jobs` |
//! | 10 | `config`, `api` |
//! | 11 | `cli`, the crate root (`lib.rs`, `main.rs`) |
//!
//! (the command line is the outermost edge. The API and the command line never import each
//! other, with one exception: `src/cli/serve.rs` starts the API. Whatever both need — the
//! input parsers, opening the store with the bundled data, API tokens — lives below both.)
//! The checker reads every `.rs` file under
//! `src/` (comments removed), takes every `crate::…` path (in `use` trees too, e.g.
//! `crate::{a, b::c}`) and every `super::` chain that leaves the file's top-level
//! module, and reports each whose target module ranks above the importing one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The rank table above.
const RANKS: &[(&str, u32)] = &[
    ("physics", 0),
    ("units", 0),
    ("work", 0),
    ("domain", 1),
    ("bundled", 2),
    ("input", 2),
    ("elements", 2),
    ("space_weather", 2),
    ("estimate", 3),
    ("model", 4),
    ("predict", 5),
    ("simulation", 5),
    ("evaluate", 6),
    ("rules", 7),
    ("products", 7),
    ("store", 8),
    ("jobs", 9),
    ("config", 10),
    ("api", 10),
    ("cli", 11),
];

/// Imports that break the layering, each to be removed with the change that moves what it
/// imports: (importing file, the import as written up to its module). An entry that no
/// longer matches an import fails the test, so none outlives its import. None today.
const ALLOWED_UPWARD: &[(&str, &str)] = &[];

/// The one file of the command line that may import the API: `serve` starts it.
const CLI_FILE_STARTING_THE_API: &str = "cli/serve.rs";

fn rank(module: &str) -> Option<u32> {
    RANKS.iter().find(|(m, _)| *m == module).map(|(_, r)| *r)
}

/// One import that breaks the layering.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Violation {
    /// File, relative to `src/`.
    file: String,
    /// The import's path as written (`crate::store::Store`, `super::super::jobs::alerts`).
    import: String,
    /// Importing module and its rank.
    from: (String, u32),
    /// Imported module and its rank.
    to: (String, u32),
}

/// The source without comments (string literals kept: `#[serde(with = "crate::…")]` is
/// a real dependency).
fn strip_comments(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c == b'"' || (c == b'r' && matches!(b.get(i + 1), Some(b'"') | Some(b'#'))) {
            // A string literal (plain or raw), copied through.
            let start = i;
            let mut hashes = 0;
            if c == b'r' {
                i += 1;
                while b.get(i) == Some(&b'#') {
                    hashes += 1;
                    i += 1;
                }
                if b.get(i) != Some(&b'"') {
                    // `r#ident`, not a string.
                    out.push_str(&src[start..i]);
                    continue;
                }
            }
            i += 1;
            while i < b.len() {
                if c != b'r' && b[i] == b'\\' {
                    i += 2;
                    continue;
                }
                if b[i] == b'"' && (0..hashes).all(|k| b.get(i + 1 + k) == Some(&b'#')) {
                    i += 1 + hashes;
                    break;
                }
                i += 1;
            }
            out.push_str(&src[start..i.min(b.len())]);
        } else if c == b'\'' {
            // A char literal ('x', '\n', '"') is skipped; a lifetime is kept.
            if b.get(i + 1) == Some(&b'\\') {
                i += 2;
                while i < b.len() && b[i] != b'\'' {
                    i += 1;
                }
                i += 1;
            } else if b.get(i + 2) == Some(&b'\'') {
                i += 3;
            } else {
                let ch = src[i + 1..].chars().next();
                match ch {
                    Some(ch) if src[i + 1 + ch.len_utf8()..].starts_with('\'') => {
                        i += 2 + ch.len_utf8();
                    }
                    _ => {
                        out.push('\'');
                        i += 1;
                    }
                }
            }
        } else {
            let ch = src[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// The identifier at the start of `s` (after whitespace).
fn leading_ident(s: &str) -> &str {
    let s = s.trim_start();
    let end = s.find(|c: char| !is_ident(c)).unwrap_or(s.len());
    &s[..end]
}

/// The path `a::b::c` at the start of `s`, up to a group (`::{`), a glob or its end.
fn leading_path(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    loop {
        let id = leading_ident(rest);
        if id.is_empty() {
            break;
        }
        if !out.is_empty() {
            out.push_str("::");
        }
        out.push_str(id);
        let after = &rest.trim_start()[id.len()..];
        match after.strip_prefix("::") {
            Some(next) if next.trim_start().starts_with(|c: char| is_ident(c)) => rest = next,
            _ => break,
        }
    }
    out
}

/// The first segments of every path in a `use` tree group starting just after `{`.
fn group_heads(s: &str) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut at_item_start = true;
    for (k, c) in s.char_indices() {
        match c {
            '{' => {
                depth += 1;
                at_item_start = false;
            }
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => at_item_start = true,
            c if c.is_whitespace() => {}
            _ if at_item_start && depth == 0 => {
                let path = leading_path(&s[k..]);
                if !path.is_empty() {
                    heads.push(path);
                }
                at_item_start = false;
            }
            _ => {}
        }
    }
    heads
}

/// The module path of a file relative to `src/` (`predict/engine.rs` → [predict,
/// engine]; `lib.rs`, `main.rs` → []).
fn module_path(file: &str) -> Vec<String> {
    let p = file.trim_end_matches(".rs");
    let mut parts: Vec<String> = p.split('/').map(str::to_string).collect();
    if matches!(parts.last().map(String::as_str), Some("mod")) {
        parts.pop();
    }
    if parts.len() == 1 && matches!(parts[0].as_str(), "lib" | "main") {
        parts.clear();
    }
    parts
}

/// The module a path written after `crate::` names (its first segment).
fn head_of(path: &str) -> String {
    path.split("::").next().unwrap_or("").to_string()
}

/// Every top-level module a file imports, with the import's path as written.
fn imports(file: &str, src: &str) -> Vec<(String, String)> {
    let text = strip_comments(src);
    let own = module_path(file);
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let preceded_by_ident = |k: usize| {
        k > 0 && {
            let prev = text[..k].chars().next_back().unwrap_or(' ');
            is_ident(prev) || prev == '$'
        }
    };
    for (k, _) in text.match_indices("crate::") {
        if preceded_by_ident(k) {
            continue;
        }
        let rest = &text[k + "crate::".len()..];
        if rest.trim_start().starts_with('{') {
            let open = rest.find('{').unwrap_or(0);
            for path in group_heads(&rest[open + 1..]) {
                out.push((head_of(&path), format!("crate::{path}")));
            }
        } else {
            let path = leading_path(rest);
            if !path.is_empty() {
                out.push((head_of(&path), format!("crate::{path}")));
            }
        }
    }
    let mut k = 0;
    while let Some(off) = text[k..].find("super::") {
        let start = k + off;
        k = start + "super::".len();
        if preceded_by_ident(start) || (start >= 2 && &bytes[start - 2..start] == b"::") {
            continue;
        }
        let mut levels = 1;
        while text[k..].starts_with("super::") {
            levels += 1;
            k += "super::".len();
        }
        if levels < own.len() {
            continue; // stays inside the file's top-level module
        }
        // Resolves to the crate root: the next segment names the module.
        let rest = &text[k..];
        let prefix = "super::".repeat(levels);
        if rest.trim_start().starts_with('{') {
            let open = rest.find('{').unwrap_or(0);
            for path in group_heads(&rest[open + 1..]) {
                out.push((head_of(&path), format!("{prefix}{path}")));
            }
        } else {
            let path = leading_path(rest);
            if !path.is_empty() {
                out.push((head_of(&path), format!("{prefix}{path}")));
            }
        }
    }
    out
}

/// The upward imports (and api ↔ cli imports) among `files` (path relative to `src/`,
/// source).
fn violations(files: &[(String, String)]) -> Vec<Violation> {
    let mut out = Vec::new();
    for (file, src) in files {
        let own = module_path(file);
        let (from, from_rank) = match own.first() {
            Some(m) => match rank(m) {
                Some(r) => (m.clone(), r),
                None => panic!("src/{file}: module {m:?} is not in the rank table"),
            },
            None => continue, // the crate root declares and may use every module
        };
        for (target, written) in imports(file, src) {
            let Some(to_rank) = rank(&target) else {
                continue; // an item of the crate root, or the own module's item
            };
            let cli_uses_api =
                from == "cli" && target == "api" && file != CLI_FILE_STARTING_THE_API;
            if to_rank > from_rank || cli_uses_api {
                out.push(Violation {
                    file: file.clone(),
                    import: written,
                    from: (from.clone(), from_rank),
                    to: (target, to_rank),
                });
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Every `.rs` file under `dir`, as (path relative to `root`, source).
fn read_tree(root: &Path, dir: &Path, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            read_tree(root, &path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let rel = path
                .strip_prefix(root)
                .expect("under src")
                .to_string_lossy()
                .replace('\\', "/");
            let src = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
            out.push((rel, src));
        }
    }
}

fn src_files() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    read_tree(&root, &root, &mut files);
    assert!(
        files.len() > 50,
        "only {} files under {}",
        files.len(),
        root.display()
    );
    files
}

#[test]
fn src_imports_only_from_its_own_rank_or_below() {
    let found = violations(&src_files());
    let mut unexpected = Vec::new();
    let mut used: BTreeMap<(&str, &str), bool> =
        ALLOWED_UPWARD.iter().map(|e| (*e, false)).collect();
    for v in &found {
        match used.get_mut(&(v.file.as_str(), v.import.as_str())) {
            Some(seen) => *seen = true,
            None => unexpected.push(v),
        }
    }
    assert!(
        unexpected.is_empty(),
        "upward imports (module rank → imported rank):\n{}",
        unexpected
            .iter()
            .map(|v| format!(
                "  src/{}: {} ({} {} → {} {})",
                v.file, v.import, v.from.0, v.from.1, v.to.0, v.to.1
            ))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let stale: Vec<_> = used
        .iter()
        .filter(|(_, seen)| !**seen)
        .map(|(e, _)| e)
        .collect();
    assert!(
        stale.is_empty(),
        "allow-list entries whose import is gone (remove them): {stale:?}"
    );
}

#[test]
fn every_top_level_module_is_in_the_rank_table() {
    for (file, _) in src_files() {
        if let Some(m) = module_path(&file).first() {
            assert!(rank(m).is_some(), "src/{file}: {m} has no rank");
        }
    }
}

fn one(file: &str, src: &str) -> Vec<Violation> {
    violations(&[(file.to_string(), src.to_string())])
}

#[test]
fn the_checker_fails_on_a_synthetic_upward_import() {
    // A `use` of a higher layer, in each spelling the checker reads.
    let v = one("physics/orbit.rs", "use crate::store::Store;\n");
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0].import, "crate::store::Store");
    assert_eq!((v[0].from.1, v[0].to.1), (0, 8));
    let v = one(
        "estimate/mod.rs",
        "use crate::{domain::DailyRecord, predict::Mode};\n",
    );
    assert_eq!(
        v.iter().map(|v| v.to.0.as_str()).collect::<Vec<_>>(),
        ["predict"]
    );
    let v = one(
        "model/trend.rs",
        "fn f() -> crate::evaluate::Evaluation { todo!() }\n",
    );
    assert_eq!(v.len(), 1, "{v:?}");
    // `super::` chains that leave the module: store/jobs.rs → super::super::jobs.
    let v = one("store/jobs.rs", "use super::super::jobs::alerts::Alert;\n");
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!(v[0].import, "super::super::jobs::alerts::Alert");
    let v = one("predict/mod.rs", "use super::evaluate::Evaluation;\n");
    assert_eq!(v.len(), 1, "{v:?}");
    // The API never reaches into the command line; the command line may start the API.
    assert_eq!(
        one("api/runs.rs", "use crate::cli::predict::PredictArgs;\n").len(),
        1
    );
    assert!(one("cli/serve.rs", "use crate::api::router;\n").is_empty());
    // Nor does any other command reach into the API: what both need lives below both.
    let v = one(
        "cli/source.rs",
        "use crate::api::dto::{SatelliteDto, records_from_csv};\n",
    );
    assert_eq!(v.len(), 1, "{v:?}");
    assert_eq!((v[0].from.1, v[0].to.1), (11, 10));
    assert_eq!(
        one("cli/nightly.rs", "crate::api::open_store(&s)\n").len(),
        1
    );
    // What is not an upward import.
    assert!(
        one(
            "predict/engine.rs",
            "use super::Mode;\nuse crate::model::Trend;\n"
        )
        .is_empty()
    );
    assert!(
        one(
            "physics/orbit.rs",
            "// see crate::store\n/// [`crate::jobs`]\n"
        )
        .is_empty()
    );
    assert!(
        one(
            "estimate/mod.rs",
            "pub(crate) fn f() {}\nlet c = '\"'; use crate::physics;\n"
        )
        .is_empty()
    );
    assert!(one("predict/mode.rs", "mod tests { use super::*; }\n").is_empty());
    assert!(
        one(
            "store/mod.rs",
            "#[serde(with = \"crate::predict::mode::stored\")]\n"
        )
        .is_empty()
    );
    assert_eq!(
        one("model/mod.rs", "#[serde(with = \"crate::store::x\")]\n").len(),
        1,
        "paths in attribute strings count"
    );
}

#[test]
fn module_paths_follow_the_files() {
    assert_eq!(module_path("predict/engine.rs"), ["predict", "engine"]);
    assert_eq!(module_path("predict/mod.rs"), ["predict"]);
    assert!(module_path("lib.rs").is_empty());
    assert_eq!(module_path("units.rs"), ["units"]);
}
