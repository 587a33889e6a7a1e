//! `docs/scenario.md` keeps step with the scenario structs: every key of a resolved scenario of
//! each structure kind has a row in its table of the document, every row names a key that
//! exists, and every default written there as a single TOML value is the one the code fills in.
//!
//! Rows are the table lines `| `key` | unit | default | allowed | meaning |` under a heading
//! naming the table (`## `[ice]``, `## Top level` for `title`); the shape's keys are under
//! `### `kind = "cone"`` (or in the `[structure.shape]` table itself, as `kind` is).
//!
//! Optional keys without a fixed default and keys not written while at their default are set
//! in the `FULL` scenarios, so that the resolved TOML has them too. A new optional key, or a
//! new shape kind, must be added there (the mesh kind, which reads a file, in
//! `mesh_scenarios`).
use icepd::scenario::Scenario;
use toml::{Table, Value};

/// One scenario per kind with only the required keys: their resolved values are the defaults.
const MINIMAL: [(&str, &str); 4] = [
    (
        "ship_bow",
        r#"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.4
[structure]
speed_kn = 2.0
[structure.shape]
kind = "ship_bow"
length_m = 4.0
breadth_m = 3.0
depth_m = 2.0
draught_m = 1.0
stem_angle_deg = 30.0
waterline_angle_deg = 20.0
"#,
    ),
    (
        "vertical_cylinder",
        r#"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.4
[structure]
speed_kn = 2.0
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.5
height_m = 2.0
"#,
    ),
    (
        "cone",
        r#"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.4
[structure]
speed_kn = 2.0
[structure.shape]
kind = "cone"
base_radius_m = 1.5
top_radius_m = 0.5
height_m = 2.0
waterline_z_m = 1.2
"#,
    ),
    (
        "sphere",
        r#"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.4
[structure]
speed_kn = 2.0
[structure.shape]
kind = "sphere"
radius_m = 0.8
"#,
    ),
];

/// Every optional key that a resolved scenario leaves out unless it is given (no fixed
/// default, or not written while at its default).
const FULL: [(&str, &str); 2] = [
    (
        "ship_bow",
        r#"
title = "every optional key"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.4
layers = 2
tensile_strength_pa = 1.0e6
compressive_strength_pa = 5.0e6
[water]
buoyancy = "hydrostatic"
sheet_interval_s = 0.05
added_mass_factor = 1.0
[structure]
speed_kn = 2.0
particle_spacing_m = 0.1
track_offset_m = 0.5
[structure.shape]
kind = "ship_bow"
length_m = 4.0
breadth_m = 3.0
depth_m = 2.0
draught_m = 1.0
stem_angle_deg = 30.0
waterline_angle_deg = 20.0
[contact]
exit_speed_m_s = 2.0
ice_friction = 0.3
[ship]
bow_length_m = 4.0
parallel_length_m = 20.0
[run]
dt_s = 1.0e-5
panel_sides_m = [1.0, 3.0]
"#,
    ),
    (
        "vertical_cylinder",
        r#"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.4
[ice.floes]
mean_size_m = 2.0
seed = 7
[structure]
speed_m_per_s = 0.5
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.5
height_m = 2.0
waterline_z_m = 1.0
[structure.mount]
mass_kg = 1.0e5
natural_frequency_hz = 2.0
"#,
    ),
];

/// A key of a resolved scenario: its table (`ice`, `structure.shape`, `` for `title`), the
/// shape kind for the shape's keys, its name and value.
#[derive(Debug)]
struct Key {
    table: String,
    kind: Option<String>,
    name: String,
    value: Value,
}

impl Key {
    fn path(&self) -> String {
        if self.table.is_empty() {
            self.name.clone()
        } else {
            format!("{}.{}", self.table, self.name)
        }
    }
}

/// A row of the document's key tables.
#[derive(Debug)]
struct Row {
    table: String,
    kind: Option<String>,
    key: String,
    default: String,
    line: usize,
}

impl Row {
    /// Whether this row documents `k`: same table and name, and for a shape key a row under
    /// its kind or in the `[structure.shape]` table itself.
    fn documents(&self, k: &Key) -> bool {
        self.table == k.table && self.key == k.name && (self.kind.is_none() || self.kind == k.kind)
    }
}

fn flatten(prefix: &str, t: &Table, kind: Option<&str>, out: &mut Vec<Key>) {
    for (name, v) in t {
        let path = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}.{name}")
        };
        match v {
            Value::Table(inner) => flatten(&path, inner, kind, out),
            _ => out.push(Key {
                table: prefix.to_string(),
                kind: (prefix == "structure.shape").then(|| kind.unwrap().to_string()),
                name: name.clone(),
                value: v.clone(),
            }),
        }
    }
}

/// The keys of the resolved scenario of `text` (of shape `kind`).
fn resolved_keys(kind: &str, text: &str) -> Vec<Key> {
    let s = Scenario::from_toml(text).unwrap_or_else(|e| panic!("{kind} scenario: {e}"));
    let t: Table = s.resolved_toml().parse().expect("resolved TOML parses");
    let written = t["structure"]["shape"]["kind"].as_str();
    assert_eq!(written, Some(kind), "shape kind of the {kind} scenario");
    let mut out = Vec::new();
    flatten("", &t, Some(kind), &mut out);
    out
}

/// Splits a Markdown table row into its cells (`\|` is a `|` inside a cell).
fn cells(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut chars = line.trim().chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                out.last_mut().unwrap().push('|');
                chars.next();
            }
            '|' => out.push(String::new()),
            _ => out.last_mut().unwrap().push(c),
        }
    }
    // The text before the first and after the last `|`.
    out.remove(0);
    out.pop();
    out.into_iter().map(|c| c.trim().to_string()).collect()
}

/// The text of `cell` when it is exactly one code span (`` `x` ``).
fn code_span(cell: &str) -> Option<&str> {
    let inner = cell.strip_prefix('`')?.strip_suffix('`')?;
    (!inner.contains('`')).then_some(inner)
}

/// The key rows of the document, with the table and shape kind of the heading they are under.
fn rows(doc: &str) -> Vec<Row> {
    let mut out = Vec::new();
    let mut table: Option<String> = None;
    let mut kind: Option<String> = None;
    for (n, line) in doc.lines().enumerate() {
        if let Some(h) = line.strip_prefix("## ") {
            kind = None;
            table = if h.trim() == "Top level" {
                Some(String::new())
            } else {
                h.split('`')
                    .find_map(|s| s.strip_prefix('[')?.strip_suffix(']'))
                    .map(str::to_string)
            };
        } else if let Some(h) = line.strip_prefix("### ") {
            kind = h
                .split('`')
                .find_map(|s| s.strip_prefix("kind = \"")?.strip_suffix('"'))
                .map(str::to_string);
        } else if let (Some(t), true) = (&table, line.starts_with("| `")) {
            let c = cells(line);
            assert!(
                c.len() == 5,
                "docs/scenario.md line {}: a key row has 5 cells (key, unit, default, allowed, meaning): {line}",
                n + 1
            );
            let key = code_span(&c[0]).unwrap_or_else(|| {
                panic!(
                    "docs/scenario.md line {}: the key cell is one code span: {line}",
                    n + 1
                )
            });
            out.push(Row {
                table: t.clone(),
                kind: kind.clone(),
                key: key.to_string(),
                default: c[2].clone(),
                line: n + 1,
            });
        }
    }
    out
}

fn doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scenario.md");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The mesh kind reads a file: a 2 × 2 × 2 m box written for these tests, then a minimal
/// scenario (the file only) and one with every mesh key.
fn mesh_scenarios() -> [(&'static str, String); 2] {
    // Written once per test binary: the tests run in parallel, and one rewriting the file
    // while another read it made the reader see a truncated STL (a failure seen in session 37).
    static FILE: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    let file = FILE.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("icepd-test-reference-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("box.stl");
        let tris = icepd::bodies::mesh::box_triangles(
            glam::DVec3::new(-2.0, -1.0, -1.0),
            glam::DVec3::new(0.0, 1.0, 1.0),
        );
        std::fs::write(&file, icepd::bodies::mesh::write_binary_stl(&tris)).unwrap();
        file
    });
    let text = |extra: &str| {
        format!(
            "[ice]\nlength_m = 6.0\nwidth_m = 6.0\nthickness_m = 0.4\n[structure]\nspeed_kn = 2.0\n\
             [structure.shape]\nkind = \"mesh\"\nfile = \"{}\"\n{extra}",
            file.display()
        )
    };
    [
        ("mesh", text("")),
        (
            "mesh",
            text("scale = 1.0\noffset_m = [0.0, 0.0, 0.0]\nwaterline_entrance_m = 1.5\n"),
        ),
    ]
}

fn all_keys() -> Vec<Key> {
    let meshes = mesh_scenarios();
    MINIMAL
        .iter()
        .chain(FULL.iter())
        .map(|(kind, text)| (*kind, text.to_string()))
        .chain(meshes)
        .flat_map(|(kind, text)| resolved_keys(kind, &text))
        .collect()
}

/// Where a key's row belongs, for the failure message.
fn heading(k: &Key) -> String {
    match (&k.kind, k.table.as_str()) {
        (Some(kind), _) => format!("### `kind = \"{kind}\"`"),
        (None, "") => "## Top level".into(),
        (None, t) => format!("## `[{t}]`"),
    }
}

#[test]
fn every_resolved_key_has_a_row() {
    let rows = rows(&doc());
    let mut missing: Vec<String> = all_keys()
        .iter()
        .filter(|k| !rows.iter().any(|r| r.documents(k)))
        .map(|k| format!("{} (a row | `{}` | under {})", k.path(), k.name, heading(k)))
        .collect();
    missing.sort();
    missing.dedup();
    assert!(
        missing.is_empty(),
        "docs/scenario.md has no row for {} key(s):\n  {}",
        missing.len(),
        missing.join("\n  ")
    );
}

#[test]
fn every_row_names_a_key() {
    let keys = all_keys();
    let unknown: Vec<String> = rows(&doc())
        .iter()
        .filter(|r| !keys.iter().any(|k| r.documents(k)))
        .map(|r| {
            let kind = r
                .kind
                .as_deref()
                .map(|k| format!(" (kind {k})"))
                .unwrap_or_default();
            format!("line {}: `{}` in [{}]{kind}", r.line, r.key, r.table)
        })
        .collect();
    assert!(
        unknown.is_empty(),
        "docs/scenario.md documents key(s) that no resolved scenario has:\n  {}",
        unknown.join("\n  ")
    );
}

/// Numbers compare as reals (`10` in the document, `10.0` in the TOML), arrays element-wise.
fn same(a: &Value, b: &Value) -> bool {
    let real = |v: &Value| match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(x) => Some(*x),
        _ => None,
    };
    match (a, b, real(a), real(b)) {
        (_, _, Some(x), Some(y)) => x == y || (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
        (Value::Array(x), Value::Array(y), _, _) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same(a, b))
        }
        _ => a == b,
    }
}

#[test]
fn literal_defaults_match_the_code() {
    let rows = rows(&doc());
    let mut wrong = Vec::new();
    let [minimal_mesh, _] = mesh_scenarios();
    let minimal = MINIMAL
        .iter()
        .map(|(kind, text)| (*kind, text.to_string()))
        .chain([minimal_mesh]);
    for (kind, text) in minimal {
        for k in resolved_keys(kind, &text) {
            // The kind's own row before the shape table's.
            let Some(row) = rows
                .iter()
                .filter(|r| r.documents(&k))
                .max_by_key(|r| r.kind.is_some())
            else {
                continue; // reported by every_resolved_key_has_a_row
            };
            let Some(literal) = code_span(&row.default) else {
                continue; // "required", or a default in words
            };
            let documented = format!("v = {literal}")
                .parse::<Table>()
                .ok()
                .and_then(|mut t| t.remove("v"));
            match documented {
                Some(v) if same(&v, &k.value) => {}
                _ => wrong.push(format!(
                    "line {}: {} default `{literal}`, the code's is {} ({kind} scenario)",
                    row.line,
                    k.path(),
                    k.value
                )),
            }
        }
    }
    wrong.sort();
    wrong.dedup();
    assert!(
        wrong.is_empty(),
        "docs/scenario.md gives other defaults than the code:\n  {}",
        wrong.join("\n  ")
    );
}
