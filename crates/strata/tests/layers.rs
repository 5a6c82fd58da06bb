//! The library's modules form layers (docs/architecture.md, "Layers"): data flows one way,
//! scenario file → problem → controller → simulator → trajectory → metrics and checks → files,
//! and no module imports one above it.
//!
//! The check reads every `src/**/*.rs`, maps each file to its top-level module and collects the
//! crate modules it references in code — `crate::x` paths (in `use` and inline, groups
//! `crate::{x, y}` included) and `super::` paths resolved against the file's place — with
//! comments, string literals and `#[cfg(test)]` items left out (a test may reach any layer;
//! a doc link is no dependency). Each reference must be allowed by [`ALLOWED`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Module → the modules it may use, bottom to top. A module may also use whatever the modules
/// it lists may use (the relation is transitive), so each line names the floor just below it.
/// Modules on one floor do not use each other; `lib.rs` itself may use every module.
const ALLOWED: &[(&str, &[&str])] = &[
    // Ground floor: the error enums of each concern, the controller's measurement message and
    // the compact writing of numbers.
    ("error", &[]),
    ("observation", &[]),
    ("number", &[]),
    // Models and what needs only a model.
    ("model", &["error", "observation", "number"]),
    ("bounds", &["model"]),
    ("equations", &["model"]),
    ("plants", &["model"]),
    ("analysis", &["model"]),
    // The problem description: the parametrisations clip their moves to the bounds, the
    // problem holds a parametrisation.
    (
        "parametrize",
        &["bounds", "equations", "plants", "analysis"],
    ),
    ("problem", &["parametrize"]),
    // Prediction and the solvers on top of it.
    ("predict", &["problem"]),
    ("ga", &["problem"]),
    ("solve", &["predict", "ga"]),
    ("estimate", &["solve"]),
    ("control", &["estimate"]),
    // Closed loop and what is made of its trajectory.
    ("sim", &["control"]),
    ("figure", &["sim"]),
    ("io", &["figure"]),
    // Files in: the scenario description; above it the umbrella `StrataError` over the errors
    // of every layer up to the scenario, which the campaigns, the papers' experiments and the
    // benchmarks return.
    ("scenario", &["io"]),
    ("strata_error", &["scenario"]),
    // A scenario's controller stepped from outside the simulator, on a live plant.
    ("online", &["strata_error"]),
    ("sweep", &["online"]),
    ("catalogue", &["sweep"]),
    ("bench", &["catalogue"]),
];

/// The modules `module` may use: its list in [`ALLOWED`] and, through them, theirs.
fn allowed(module: &str) -> BTreeSet<&'static str> {
    let direct: BTreeMap<&str, &[&'static str]> = ALLOWED.iter().copied().collect();
    let mut reached = BTreeSet::new();
    let mut stack: Vec<&'static str> = direct.get(module).map_or(Vec::new(), |l| l.to_vec());
    while let Some(next) = stack.pop() {
        if reached.insert(next) {
            stack.extend(direct.get(next).copied().unwrap_or_default());
        }
    }
    reached
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// `text` with comments, string and character literals blanked (newlines kept, so the char
/// positions and line numbers are those of the source).
fn code_only(text: &str) -> Vec<char> {
    let s: Vec<char> = text.chars().collect();
    let mut out = s.clone();
    let blank = |out: &mut Vec<char>, from: usize, to: usize| {
        for c in &mut out[from..to.min(s.len())] {
            if *c != '\n' {
                *c = ' ';
            }
        }
    };
    let at = |i: usize, pat: &str| {
        pat.chars()
            .enumerate()
            .all(|(j, p)| s.get(i + j) == Some(&p))
    };
    let mut i = 0;
    while i < s.len() {
        let before_ident = i > 0 && is_ident(s[i - 1]);
        if at(i, "//") {
            let end = (i..s.len()).find(|&j| s[j] == '\n').unwrap_or(s.len());
            blank(&mut out, i, end);
            i = end;
        } else if at(i, "/*") {
            let (mut depth, mut j) = (0usize, i);
            while j < s.len() {
                if at(j, "/*") {
                    depth += 1;
                    j += 2;
                } else if at(j, "*/") {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            blank(&mut out, i, j);
            i = j;
        } else if !before_ident && (s[i] == 'r' || (s[i] == 'b' && s.get(i + 1) == Some(&'r'))) {
            // A raw string r"…", r#"…"#, br"…" (or an identifier starting with r or br).
            let start = if s[i] == 'b' { i + 2 } else { i + 1 };
            let hashes = (start..s.len()).take_while(|&j| s[j] == '#').count();
            if s.get(start + hashes) == Some(&'"') {
                let close: String = std::iter::once('"')
                    .chain("#".repeat(hashes).chars())
                    .collect();
                let mut j = start + hashes + 1;
                while j < s.len() && !at(j, &close) {
                    j += 1;
                }
                let end = j + close.chars().count();
                blank(&mut out, i, end);
                i = end;
            } else {
                i += 1;
            }
        } else if s[i] == '"' {
            let mut j = i + 1;
            while j < s.len() && s[j] != '"' {
                j += if s[j] == '\\' { 2 } else { 1 };
            }
            blank(&mut out, i, j + 1);
            i = j + 1;
        } else if s[i] == '\'' {
            // A character literal ('a', '\n', '\u{..}'); otherwise a lifetime or label.
            if s.get(i + 1) == Some(&'\\') {
                let end = (i + 2..s.len()).find(|&j| s[j] == '\'').unwrap_or(s.len());
                blank(&mut out, i, end + 1);
                i = end + 1;
            } else if s.get(i + 2) == Some(&'\'') {
                blank(&mut out, i, i + 3);
                i += 3;
            } else {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    out
}

/// The index of the brace that closes the one at `open`.
fn closing_brace(s: &[char], open: usize) -> usize {
    let mut depth = 0usize;
    for (j, &c) in s.iter().enumerate().skip(open) {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return j;
                }
            }
            _ => {}
        }
    }
    s.len()
}

/// Blanks every item marked `#[cfg(test)]`: up to its `;`, or its `{ … }` block.
fn without_tests(mut s: Vec<char>) -> Vec<char> {
    let marker: Vec<char> = "#[cfg(test)]".chars().collect();
    let mut i = 0;
    while i + marker.len() <= s.len() {
        if s[i..i + marker.len()] != marker[..] {
            i += 1;
            continue;
        }
        let mut end = i + marker.len();
        while end < s.len() && s[end] != ';' && s[end] != '{' {
            end += 1;
        }
        if end < s.len() && s[end] == '{' {
            end = closing_brace(&s, end);
        }
        let stop = (end + 1).min(s.len());
        for c in &mut s[i..stop] {
            if *c != '\n' {
                *c = ' ';
            }
        }
        i = end + 1;
    }
    s
}

/// The word starting at `i` (empty when `s[i]` is not an identifier character).
fn word(s: &[char], i: usize) -> String {
    s[i.min(s.len())..]
        .iter()
        .take_while(|c| is_ident(**c))
        .collect()
}

fn skip_space(s: &[char], mut i: usize) -> usize {
    while i < s.len() && s[i].is_whitespace() {
        i += 1;
    }
    i
}

/// Whether `s[i..]` starts with `::` (spaces allowed around it).
fn path_separator(s: &[char], i: usize) -> Option<usize> {
    let i = skip_space(s, i);
    (s.get(i) == Some(&':') && s.get(i + 1) == Some(&':')).then(|| skip_space(s, i + 2))
}

/// The first names of the path starting at `i`: one name, or each name of a `{a, b::c}` group.
fn first_names(s: &[char], i: usize) -> Vec<String> {
    if s.get(i) != Some(&'{') {
        return vec![word(s, i)];
    }
    let end = closing_brace(s, i);
    let (mut names, mut depth, mut expect) = (Vec::new(), 0usize, true);
    let mut j = i + 1;
    while j < end {
        match s[j] {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => expect = true,
            c if expect && depth == 0 && is_ident(c) => {
                let name = word(s, j);
                j += name.chars().count();
                names.push(name);
                expect = false;
                continue;
            }
            _ => {}
        }
        j += 1;
    }
    names
}

/// The crate modules a file references in code, with their 1-based lines: `file` is the path
/// under `src/` (`sim/runner.rs`), `reexports` maps the names `lib.rs` re-exports to their
/// module (`StrataError` → `strata_error`), `modules` are the top-level modules.
fn references(
    file: &str,
    text: &str,
    modules: &BTreeSet<String>,
    reexports: &BTreeMap<String, String>,
) -> Vec<(usize, String)> {
    let s = without_tests(code_only(text));
    let mut path: Vec<String> = file
        .trim_end_matches(".rs")
        .split('/')
        .map(str::to_string)
        .collect();
    if path.last().is_some_and(|p| p == "mod" || p == "lib") {
        path.pop();
    }
    // Inline modules (`mod name { … }`): their spans, for resolving `super::` inside them.
    let mut inline: Vec<(usize, usize, String)> = Vec::new();
    for i in 0..s.len() {
        if (i == 0 || !is_ident(s[i - 1])) && word(&s, i) == "mod" {
            let name_at = skip_space(&s, i + 3);
            let name = word(&s, name_at);
            let brace = skip_space(&s, name_at + name.chars().count());
            if !name.is_empty() && s.get(brace) == Some(&'{') {
                inline.push((brace, closing_brace(&s, brace), name));
            }
        }
    }
    let top_of = |name: &str| -> Option<String> {
        if modules.contains(name) {
            Some(name.to_string())
        } else {
            reexports.get(name).cloned()
        }
    };
    let mut found = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let start_word = i == 0 || !(is_ident(s[i - 1]) || s[i - 1] == ':');
        let head = if start_word {
            word(&s, i)
        } else {
            String::new()
        };
        if head != "crate" && head != "super" {
            i += head.chars().count().max(1);
            continue;
        }
        let line = 1 + s[..i].iter().filter(|&&c| c == '\n').count();
        let Some(mut next) = path_separator(&s, i + head.chars().count()) else {
            i += head.chars().count();
            continue;
        };
        let mut targets = Vec::new();
        if head == "crate" {
            targets.extend(first_names(&s, next).iter().filter_map(|n| top_of(n)));
        } else {
            let mut base = path.clone();
            base.extend(
                inline
                    .iter()
                    .filter(|(from, to, _)| *from < i && i < *to)
                    .map(|(_, _, n)| n.clone()),
            );
            base.pop();
            while word(&s, next) == "super" {
                base.pop();
                match path_separator(&s, next + 5) {
                    Some(after) => next = after,
                    None => break,
                }
            }
            match base.first() {
                Some(top) => targets.push(top.clone()),
                None => targets.extend(first_names(&s, next).iter().filter_map(|n| top_of(n))),
            }
        }
        found.extend(targets.into_iter().map(|t| (line, t)));
        i = next;
    }
    found
}

/// Every reference of `files` (path under `src/`, text) that the table does not allow, as
/// `src/FILE:LINE: module A uses B (allowed: …)`, and every module missing from the table.
fn violations(files: &[(String, String)]) -> Vec<String> {
    let top = |file: &str| {
        let first = file.split('/').next().unwrap_or(file);
        first.trim_end_matches(".rs").to_string()
    };
    let modules: BTreeSet<String> = files
        .iter()
        .map(|(f, _)| top(f))
        .filter(|m| m != "lib")
        .collect();
    let mut reexports = BTreeMap::new();
    if let Some((_, lib)) = files.iter().find(|(f, _)| f == "lib.rs") {
        let code: String = without_tests(code_only(lib)).into_iter().collect();
        for statement in code.split(';') {
            let Some(rest) = statement.trim().strip_prefix("pub use ") else {
                continue;
            };
            let Some((module, names)) = rest.split_once("::") else {
                continue;
            };
            for name in names.trim_matches(|c| c == '{' || c == '}').split(',') {
                let name = name.rsplit(" as ").next().unwrap_or(name).trim();
                reexports.insert(name.to_string(), module.trim().to_string());
            }
        }
    }
    let known: BTreeSet<&str> = ALLOWED.iter().map(|(m, _)| *m).collect();
    let mut out: Vec<String> = modules
        .iter()
        .filter(|m| !known.contains(m.as_str()))
        .map(|m| format!("src/{m}: module {m} has no place in the layer table"))
        .collect();
    for (file, text) in files {
        let module = top(file);
        if module == "lib" {
            continue;
        }
        let may = allowed(&module);
        for (line, used) in references(file, text, &modules, &reexports) {
            if used != module && !may.contains(used.as_str()) {
                let list: Vec<&str> = may.iter().copied().collect();
                out.push(format!(
                    "src/{file}:{line}: module {module} uses {used} (allowed: {})",
                    if list.is_empty() {
                        "none".to_string()
                    } else {
                        list.join(", ")
                    }
                ));
            }
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn source_files() -> Vec<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    paths
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(&src).expect("under src");
            let rel = rel.to_string_lossy().replace('\\', "/");
            let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{rel}: {e}"));
            (rel, text)
        })
        .collect()
}

#[test]
fn no_module_imports_one_above_it() {
    let files = source_files();
    assert!(files.len() > 100, "only {} files under src/", files.len());
    let found = violations(&files);
    assert!(
        found.is_empty(),
        "{} upward imports:\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn the_table_is_acyclic_and_names_only_modules_of_the_crate() {
    let files = source_files();
    let modules: BTreeSet<String> = files
        .iter()
        .map(|(f, _)| {
            f.split('/')
                .next()
                .unwrap()
                .trim_end_matches(".rs")
                .to_string()
        })
        .collect();
    for (module, list) in ALLOWED {
        assert!(
            modules.contains(*module),
            "{module} is in the table but not in src/"
        );
        assert!(
            !allowed(module).contains(module),
            "{module} may use itself through the table"
        );
        for used in *list {
            assert!(
                ALLOWED.iter().any(|(m, _)| m == used),
                "{module} lists unknown {used}"
            );
        }
    }
    assert_eq!(allowed("error"), BTreeSet::new());
    assert!(allowed("strata_error").contains("scenario"));
    assert!(!allowed("scenario").contains("strata_error"));
}

fn synthetic(files: &[(&str, &str)]) -> Vec<String> {
    let mut all: Vec<(String, String)> = ALLOWED
        .iter()
        .map(|(m, _)| (format!("{m}.rs"), String::new()))
        .collect();
    all.push((
        "lib.rs".into(),
        "pub use strata_error::StrataError;\n".into(),
    ));
    for (file, text) in files {
        all.retain(|(f, _)| f != file);
        all.push((file.to_string(), text.to_string()));
    }
    all.sort();
    violations(&all)
}

#[test]
fn the_checker_flags_an_upward_import_with_its_file_and_line() {
    let text = "//! Errors.\n\nuse thiserror::Error;\nuse crate::scenario::ScenarioError;\n";
    assert_eq!(
        synthetic(&[("error.rs", text)]),
        ["src/error.rs:4: module error uses scenario (allowed: none)"]
    );
    // An inline path, a group, a re-export of lib.rs and `super::` out of a nested file.
    let found = synthetic(&[
        (
            "model/a.rs",
            "fn f() { let _ = crate::sim::Simulation::new; }\n",
        ),
        (
            "problem/b.rs",
            "use crate::{error::ModelError, control::Hold};\n",
        ),
        ("plants/c.rs", "use crate::StrataError;\n"),
        (
            "predict/d/e.rs",
            "use super::super::super::io::csv;\nuse super::super::Plan;\n",
        ),
    ]);
    assert_eq!(found.len(), 4, "{found:#?}");
    assert!(found[0].starts_with("src/model/a.rs:1: module model uses sim (allowed: "));
    assert!(found[1].starts_with("src/plants/c.rs:1: module plants uses strata_error"));
    assert!(found[2].starts_with("src/predict/d/e.rs:1: module predict uses io"));
    assert!(found[3].starts_with("src/problem/b.rs:1: module problem uses control"));
    assert!(found[3].contains("(allowed: analysis, bounds, equations, error, model"));
}

#[test]
fn comments_strings_and_test_modules_are_not_imports() {
    let text = r##"//! See [`Simulation`](crate::sim::Simulation).
/* a block /* nested */ crate::sim:: */
const A: &str = "crate::sim::x";
const B: &str = r#"crate::io::"#;
const C: char = '"';
fn f<'a>(x: &'a str) -> &'a str { x }
use crate::error::ModelError;
#[cfg(test)]
mod tests {
    use crate::sim::Simulation;
    use super::super::io::csv;
}
"##;
    assert_eq!(synthetic(&[("model/x.rs", text)]), Vec::<String>::new());
    let after = format!("{text}use crate::control::Hold;\n");
    assert_eq!(
        synthetic(&[("model/x.rs", after.as_str())]),
        ["src/model/x.rs:13: module model uses control (allowed: error, number, observation)"]
    );
}
