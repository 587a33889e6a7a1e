//! `docs/model.md` maps every equation of the paper to the code that implements it. This test
//! keeps the map honest: every Rust path it names (`forces::gravity_buoyancy`,
//! `PdBody::stretch`, …) must name items that exist in the crate, every `tests/*.rs` file it
//! names must exist, and Eqs. 1–16 must each have their row. The other documents under
//! `docs/` are held to the same for the code and files they name. A rename that forgets the
//! documents fails here.

use std::path::{Path, PathBuf};

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn doc(name: &str) -> String {
    let p = crate_dir().join("../../docs").join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn model_md() -> String {
    doc("model.md")
}

/// The other documents that name code: what they name must exist too.
const OTHER_DOCS: [&str; 5] = [
    "bodies.md",
    "lindqvist.md",
    "scenario.md",
    "performance.md",
    "validation.md",
];

/// Every `.rs` file under `dir`, with its text.
fn rust_files(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                out.push((p, text));
            }
        }
    }
    out.sort();
    out
}

/// Whether `text` defines `name` as an item, a field or an enum variant: `fn name`,
/// `struct name`, `name:` in a struct, … A trailing `*` in `name` matches any suffix.
fn defines(text: &str, name: &str) -> bool {
    let (stem, wildcard) = match name.strip_suffix('*') {
        Some(s) => (s, true),
        None => (name, false),
    };
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    let keywords = [
        "fn", "struct", "enum", "trait", "const", "static", "type", "mod", "union",
    ];
    let mut from = 0;
    while let Some(i) = text[from..].find(stem) {
        let at = from + i;
        from = at + stem.len();
        let before = text[..at].trim_end_matches(' ');
        let after = &text[at + stem.len()..];
        if text[..at].chars().next_back().is_some_and(is_ident) {
            continue;
        }
        if !wildcard && after.chars().next().is_some_and(is_ident) {
            continue;
        }
        let rest = after.trim_start_matches(is_ident);
        let keyword = keywords.iter().any(|k| {
            before.ends_with(k)
                && !before[..before.len() - k.len()]
                    .chars()
                    .next_back()
                    .is_some_and(is_ident)
        });
        // A field (`name: T`) or an enum variant (`Name,` / `Name {` / `Name(` on its line).
        let line_start = before.rfind('\n').map_or(0, |n| n + 1);
        let lead = before[line_start..].trim();
        let alone =
            lead.is_empty() || lead == "pub" || (lead.starts_with("pub(") && lead.ends_with(')'));
        let field = alone && rest.trim_start().starts_with(':') && !rest.starts_with("::");
        let variant = alone
            && name.starts_with(|c: char| c.is_uppercase())
            && (rest.starts_with(',') || rest.starts_with(" {") || rest.starts_with('('));
        if keyword || field || variant {
            return true;
        }
    }
    false
}

/// The Rust paths named in backticks: `a::b::c` (no spaces, at least one `::`).
fn rust_paths(md: &str) -> Vec<String> {
    let mut out: Vec<String> = md
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|t| t.contains("::") && !t.contains(' '))
        // `f(false)` names `f`.
        .map(|t| t.split('(').next().unwrap().to_string())
        .collect();
    out.sort();
    out.dedup();
    out
}

#[test]
fn every_path_in_the_model_map_names_code_that_exists() {
    let md = model_md();
    let src = crate_dir().join("src");
    let all_src = rust_files(&src);
    // The library's and the command line's tests (`cli::…` names a test of the latter).
    let test_dirs = [
        crate_dir().join("tests"),
        crate_dir().join("../icepd-cli/tests"),
    ];
    let tests: Vec<(PathBuf, String)> = test_dirs.iter().flat_map(|d| rust_files(d)).collect();
    let paths = rust_paths(&md);
    assert!(paths.len() > 50, "only {} paths found", paths.len());
    let mut missing = Vec::new();
    let others = OTHER_DOCS.iter().flat_map(|d| {
        rust_paths(&doc(d))
            .into_iter()
            .map(move |p| (d.to_string(), p))
    });
    let named = paths
        .iter()
        .map(|p| ("model.md".to_string(), p.clone()))
        .chain(others);
    for (doc_name, path) in named {
        let path = path.strip_prefix("icepd::").unwrap_or(&path);
        let segs: Vec<&str> = path.split("::").collect();
        // A path that starts with a top-level module is looked up in that module's files
        // (its items may be re-exported from a submodule); one that starts with a type, or
        // with a test file's name, anywhere in the crate and its tests.
        // `tests/kernel.rs::name` is the test `name` of `tests/kernel.rs`.
        let module = segs[0]
            .strip_prefix("tests/")
            .and_then(|f| f.strip_suffix(".rs"))
            .unwrap_or(segs[0]);
        let module_files: Vec<&(PathBuf, String)> = all_src
            .iter()
            .filter(|(p, _)| {
                let rel = p.strip_prefix(&src).unwrap();
                rel == Path::new(&format!("{module}.rs")) || rel.starts_with(module)
            })
            .collect();
        let test_file: Vec<&(PathBuf, String)> = tests
            .iter()
            .filter(|(p, _)| p.file_stem().is_some_and(|f| f == module))
            .collect();
        let (scope, items): (Vec<&(PathBuf, String)>, &[&str]) = if !module_files.is_empty() {
            (module_files, &segs[1..])
        } else if !test_file.is_empty() {
            (test_file, &segs[1..])
        } else {
            (all_src.iter().chain(&tests).collect(), &segs[..])
        };
        for item in items {
            if *item == "tests" {
                continue; // `mod tests` is a convention, its functions are checked
            }
            if !scope.iter().any(|(_, text)| defines(text, item)) {
                missing.push(format!("{doc_name}: `{path}`: no `{item}`"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/ names code that does not exist:\n{}",
        missing.join("\n")
    );
}

#[test]
fn every_test_file_and_doc_in_the_model_map_exists() {
    let mut missing = Vec::new();
    let docs = std::iter::once("model.md").chain(OTHER_DOCS);
    for name in docs {
        let md = doc(name);
        for token in md.split('`').skip(1).step_by(2) {
            // Prose (spaces) and patterns (`docs/results/<study>/README.md`) are not files.
            if token.contains(' ') || token.contains('<') {
                continue;
            }
            // A test file of the library or of the command line; a document.
            let exists = if token.starts_with("tests/") && token.ends_with(".rs") {
                crate_dir().join(token).exists()
                    || crate_dir().join("../icepd-cli").join(token).exists()
            } else if token.starts_with("docs/") && token.ends_with(".md") {
                crate_dir().join("../..").join(token).exists()
            } else {
                continue;
            };
            if !exists {
                missing.push(format!("{name}: {token}"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/ names files that do not exist: {missing:?}"
    );
}

#[test]
fn every_equation_of_the_paper_has_its_row() {
    let md = model_md();
    // An escaped `\|` inside a cell is not a column border.
    let table: Vec<String> = md
        .lines()
        .skip_while(|l| !l.starts_with("| eq. |"))
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.replace("\\|", "¦"))
        .collect();
    let eqs: Vec<&str> = table
        .iter()
        .skip(2)
        .map(|l| l.split('|').nth(1).unwrap().trim())
        .collect();
    for n in 1..=11 {
        assert!(eqs.contains(&n.to_string().as_str()), "no row for Eq. {n}");
    }
    assert!(eqs.contains(&"12–16"), "no row for Lindqvist's Eqs. 12–16");
    // Each of the paper's rows names at least one place in the code.
    for line in table.iter().skip(2) {
        let eq = line.split('|').nth(1).unwrap().trim();
        if eq != "—" {
            let place = line.split('|').nth(3).unwrap_or("");
            assert!(place.contains('`'), "Eq. {eq} names no code: {line}");
        }
    }
}

#[test]
fn the_definition_finder_tells_items_from_mentions() {
    let text = "pub fn gravity_buoyancy(x: f64) {}\nstruct A {\n    pub held_w: f64,\n}\nenum S {\n    ShipBow(B),\n}\nlet y = gravity(z);\nfn hydrostatic_sheet() {}\n";
    assert!(defines(text, "gravity_buoyancy"));
    assert!(defines(text, "held_w"));
    assert!(defines(text, "ShipBow"));
    assert!(defines(text, "hydrostatic_*"));
    assert!(defines(text, "A"));
    assert!(!defines(text, "gravity"), "a call is not a definition");
    assert!(!defines(text, "buoyancy"), "part of a name is not the name");
    assert!(
        !defines(text, "hydrostatic"),
        "a prefix without `*` is not the name"
    );
    assert!(!defines(text, "y"), "a local binding is not an item");
}

/// The README states the checkpoint format version and which older versions still resume;
/// a version bump that forgets it fails here.
#[test]
fn the_readme_states_the_checkpoint_format_version_of_the_code() {
    let p = crate_dir().join("../../README.md");
    let readme = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let v = icepd::checkpoint::VERSION;
    let stated = format!("`checkpoint.bin` (format version {v},");
    assert!(
        readme.replace('\n', " ").contains(&stated),
        "README.md must say {stated:?} (checkpoint::VERSION)"
    );
    let older = format!(
        "versions {}–{} still resume",
        icepd::checkpoint::OLDEST_READABLE,
        v - 1
    );
    assert!(
        readme.replace('\n', " ").contains(&older),
        "README.md must say {older:?} (checkpoint::OLDEST_READABLE)"
    );
}
