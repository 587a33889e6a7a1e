//! The sweep file: parsing it into cases, references and fits.

use super::*;

/// A linear fit asked for in the sweep file: `y = slope · x^x_power + intercept`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSpec {
    pub x: String,
    pub y: String,
    pub x_power: f64,
    /// A published fit to compare with (e.g. the paper's Eqs. 17–19): (slope, intercept).
    pub reference: Option<(f64, f64)>,
    pub reference_label: String,
}

/// One case of a sweep.
#[derive(Clone, Debug)]
pub struct Case {
    /// Folder name under `DIR/cases/` and row label.
    pub name: String,
    /// Legend label in plots.
    pub label: String,
    /// The case's own overrides (on top of the sweep's `[set]`).
    pub overrides: Vec<(String, Value)>,
    /// The value of each varied key in this case (`None`: not set and no default to show).
    pub values: Vec<Option<Value>>,
    /// The scenario this case runs, resolved (derived critical stretches filled in).
    pub scenario: Scenario,
    /// Reference values: (quantity, value).
    pub reference: Vec<(String, f64)>,
    /// The merged TOML table the scenario was read from (to evaluate Lindqvist between cases).
    pub(super) table: Table,
}

/// A parsed and validated sweep: every case's scenario has been read and checked.
#[derive(Clone, Debug)]
pub struct Sweep {
    pub title: String,
    /// The sweep file and its text (copied to `DIR/sweep.toml`).
    pub file: PathBuf,
    pub text: String,
    /// The base scenario file, resolved against the sweep file's folder.
    pub base: PathBuf,
    pub unset: Vec<String>,
    pub set: Vec<(String, Value)>,
    /// Varied key paths, one column each.
    pub varied: Vec<String>,
    pub cases: Vec<Case>,
    pub fits: Vec<FitSpec>,
    /// x axis of the mean-load plot (`None`: no varied key has a number in every case, so
    /// there is no such plot).
    pub plot_x: Option<String>,
    /// The mean-load plot's x axis is logarithmic (`plot_x_log = true`; for values spanning
    /// decades, all > 0).
    pub plot_x_log: bool,
    pub lindqvist: bool,
    /// Riska's curve in the mean-load plot: the sweep varies one of its inputs.
    pub riska: bool,
    pub reference_label: String,
    /// Quantities with reference values, in the order first seen.
    pub reference_quantities: Vec<String>,
}

impl Sweep {
    /// Reads a sweep file and its base scenario and builds every case.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        Sweep::load_with(path, &[])
    }

    /// [`Sweep::load`] with extra `(key path, value)` settings for every case on top of the
    /// file's `[set]` (the command line's `--set`, e.g. a coarser lattice for a quick pass).
    /// A key the sweep varies is refused: the cases would override it.
    pub fn load_with(path: &Path, extra: &[(String, Value)]) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| input(format!("cannot read sweep file {}: {e}", path.display())))?;
        Sweep::parse(path, &text, extra).map_err(|e| match e {
            SweepError::Input(m) => input(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    fn parse(path: &Path, text: &str, extra: &[(String, Value)]) -> Result<Sweep, SweepError> {
        let doc: Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e
                .span()
                .map(|r| text[..r.start.min(text.len())].matches('\n').count() + 1);
            input(match line {
                Some(l) => format!("line {l}: {}", e.message()),
                None => e.message().to_string(),
            })
        })?;
        for k in doc.keys() {
            if !SWEEP_KEYS.contains(&k.as_str()) {
                return Err(input(format!(
                    "unknown key `{k}` in the sweep file; allowed: {}",
                    SWEEP_KEYS.join(", ")
                )));
            }
        }
        let title = match doc.get("title") {
            None => path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            Some(v) => v
                .as_str()
                .ok_or_else(|| input(format!("title = {v}: must be a string")))?
                .to_string(),
        };
        let base_rel = match doc.get("base") {
            Some(Value::String(s)) => s.clone(),
            Some(v) => return Err(input(format!("base = {v}: must be a path (string)"))),
            None => {
                return Err(input(
                    "base: missing; name the base scenario, relative to the sweep file",
                ))
            }
        };
        let dir = path.parent().unwrap_or(Path::new(""));
        let base = dir.join(&base_rel);
        let base_text = std::fs::read_to_string(&base).map_err(|e| {
            input(format!(
                "base = \"{base_rel}\": cannot read {}: {e}",
                base.display()
            ))
        })?;
        // A mesh named relative to the base scenario is found from there.
        let base_text =
            crate::scenario::with_paths_from(&base_text, base.parent().unwrap_or(Path::new("")));
        // The base must be a valid scenario on its own (errors with line numbers).
        Scenario::from_toml(&base_text)
            .map_err(|e| input(format!("base scenario {}: {e}", base.display())))?;
        let mut base_table: Table = base_text
            .parse()
            .map_err(|e: toml::de::Error| input(format!("{}: {}", base.display(), e.message())))?;

        let unset: Vec<String> = match doc.get("unset") {
            None => Vec::new(),
            Some(Value::Array(a)) => a
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| input(format!("unset: {v} is not a key path (string)")))
                })
                .collect::<Result<_, _>>()?,
            Some(v) => return Err(input(format!("unset = {v}: must be a list of key paths"))),
        };
        for k in &unset {
            if remove_path(&mut base_table, k).is_none() {
                return Err(input(format!(
                    "unset: {k} is not set in the base scenario {} (nothing to remove)",
                    base.display()
                )));
            }
        }

        let set = match doc.get("set") {
            None => Vec::new(),
            Some(Value::Table(t)) => flatten_unique("[set]", t)?,
            Some(v) => return Err(input(format!("set = {v}: must be a table"))),
        };
        // A mesh file the sweep file names is found from the sweep file's folder.
        let mut set: Vec<(String, Value)> = set
            .into_iter()
            .map(|kv| crate::scenario::anchor_setting(kv, dir))
            .collect();
        // The file's own [set] is checked against its [vary]; the command line's `--set`
        // against the cases below, with a message that names the flag.
        let file_set = set.clone();
        for (k, v) in extra {
            split_path(k).map_err(|e| input(format!("--set {k}: {e}")))?;
            set.retain(|(k2, _)| k2 != k);
            set.push((k.clone(), v.clone()));
        }

        let (mut drafts, varied) =
            match (doc.get("vary"), doc.get("case")) {
                (Some(_), Some(_)) => return Err(input(
                    "give either [vary] (a product of axes) or [[case]] (explicit cases), not both",
                )),
                (None, None) => {
                    return Err(input(
                        "nothing to vary: give [vary] axes or [[case]] entries",
                    ))
                }
                (Some(Value::Table(t)), None) => axes_cases(t, &file_set)?,
                (Some(v), None) => return Err(input(format!("vary = {v}: must be a table"))),
                (None, Some(Value::Array(a))) => explicit_cases(a)?,
                (None, Some(v)) => {
                    return Err(input(format!(
                        "case = {v}: must be an array of tables ([[case]])"
                    )))
                }
            };
        for (k, _) in extra {
            let overridden = varied.iter().any(|v| v == k)
                || drafts
                    .iter()
                    .any(|d| d.overrides.iter().any(|(k2, _)| k2 == k));
            if overridden {
                return Err(input(format!(
                    "--set {k}: the sweep varies this key per case, so it cannot be set for all of them (edit the sweep file's [vary] or [[case]] instead)"
                )));
            }
        }
        for d in &mut drafts {
            d.overrides = std::mem::take(&mut d.overrides)
                .into_iter()
                .map(|kv| crate::scenario::anchor_setting(kv, dir))
                .collect();
        }
        let (reference_label, mut reference_quantities) =
            parse_reference(doc.get("reference"), &mut drafts)?;
        for d in &drafts {
            for (q, _) in &d.reference {
                if !reference_quantities.contains(q) {
                    reference_quantities.push(q.clone());
                }
            }
        }

        // Build and validate every case's scenario now, before anything runs.
        let mut cases = Vec::with_capacity(drafts.len());
        for d in drafts {
            let all: Vec<(String, Value)> = set.iter().chain(&d.overrides).cloned().collect();
            let mut scenario = scenario_with(&base_table, &all)
                .map_err(|e| input(format!("case {}: {e}", d.name)))?
                .resolved();
            // The base's title describes the base (its thickness, say); a case's plots and
            // summary are titled by the sweep and the case, unless the case sets a title.
            if !all.iter().any(|(k, _)| k == "title") {
                scenario.title = format!("{title}: {}", d.name);
            }
            let mut table = base_table.clone();
            for (k, v) in &all {
                // Cannot fail: scenario_with applied the same paths.
                let _ = set_path(&mut table, k, v.clone());
            }
            // Each varied key's value: as set, else as resolved (a default of the base).
            let resolved = Value::try_from(&scenario)
                .ok()
                .and_then(|v| v.as_table().cloned());
            let values = varied
                .iter()
                .map(|k| {
                    get_path(&table, k)
                        .or_else(|| resolved.as_ref().and_then(|t| get_path(t, k)))
                        .cloned()
                })
                .collect();
            cases.push(Case {
                name: d.name,
                label: d.label,
                overrides: d.overrides,
                values,
                scenario,
                reference: d.reference,
                table,
            });
        }

        let fits = parse_fits(doc.get("fit"), &varied, &cases)?;
        let numeric = |k: &str| -> bool {
            let i = varied.iter().position(|v| v == k);
            i.is_some_and(|i| {
                cases
                    .iter()
                    .all(|c| c.values[i].as_ref().and_then(as_f64).is_some())
            })
        };
        let plot_x = match doc.get("plot_x") {
            Some(Value::String(k)) => {
                if !numeric(k) {
                    return Err(input(format!(
                        "plot_x = \"{k}\": must be a varied key with a number in every case (varied: {})",
                        varied.join(", ")
                    )));
                }
                Some(k.clone())
            }
            Some(v) => return Err(input(format!("plot_x = {v}: must be a key path"))),
            None => fits
                .first()
                .map(|f| f.x.clone())
                .or_else(|| varied.iter().find(|k| numeric(k)).cloned()),
        };
        let plot_x_log = match doc.get("plot_x_log") {
            None => false,
            Some(Value::Boolean(b)) => *b,
            Some(v) => return Err(input(format!("plot_x_log = {v}: must be true or false"))),
        };
        if plot_x_log {
            let bad = plot_x.as_ref().and_then(|k| {
                let i = varied.iter().position(|v| v == k)?;
                cases
                    .iter()
                    .filter_map(|c| c.values[i].as_ref().and_then(as_f64))
                    .find(|x| !x.is_finite() || *x <= 0.0)
                    .map(|x| format!("plot_x_log = true: {k} = {x} in a case; a logarithmic axis needs every value > 0"))
            });
            if let Some(e) = bad {
                return Err(input(e));
            }
        }
        // The ship formulas apply to ship bows only.
        let ships = cases.iter().all(|c| sim::is_ship(&c.scenario));
        let lindqvist = match doc.get("lindqvist") {
            Some(Value::Boolean(b)) => *b,
            Some(v) => return Err(input(format!("lindqvist = {v}: must be true or false"))),
            None => {
                ships
                    && varied.iter().any(|k| {
                        LINDQVIST_INPUTS
                            .iter()
                            .any(|p| k == p || k.starts_with(&format!("{p}.")))
                    })
            }
        };
        let riska = ships
            && varied.iter().any(|k| {
                RISKA_INPUTS
                    .iter()
                    .any(|p| k == p || k.starts_with(&format!("{p}.")))
            });
        Ok(Sweep {
            riska,
            title,
            file: path.to_path_buf(),
            text: text.to_string(),
            base,
            unset,
            set,
            varied,
            cases,
            fits,
            plot_x,
            plot_x_log,
            lindqvist,
            reference_label,
            reference_quantities,
        })
    }

    /// The case folder of `case` under `out`.
    pub fn case_dir(out: &Path, case: &Case) -> PathBuf {
        out.join("cases").join(&case.name)
    }
}

/// A case before its scenario is read.
struct Draft {
    name: String,
    label: String,
    overrides: Vec<(String, Value)>,
    reference: Vec<(String, f64)>,
}

fn draft(name: String, label: String, overrides: Vec<(String, Value)>) -> Draft {
    Draft {
        name,
        label,
        overrides,
        reference: Vec::new(),
    }
}

/// Cases of a product of axes, first axis slowest; names like `thickness_m=0.75`.
fn axes_cases(t: &Table, set: &[(String, Value)]) -> Result<(Vec<Draft>, Vec<String>), SweepError> {
    let axes = flatten_unique("[vary]", t)?;
    if axes.is_empty() {
        return Err(input("[vary]: no axes"));
    }
    let mut lists = Vec::new();
    for (k, v) in &axes {
        if set.iter().any(|(s, _)| s == k) {
            return Err(input(format!(
                "{k}: is both in [set] and in [vary]; keep one"
            )));
        }
        match v {
            Value::Array(a) if !a.is_empty() => lists.push(a.clone()),
            _ => {
                return Err(input(format!(
                    "[vary] {k} = {v}: must be a non-empty list of values"
                )))
            }
        }
    }
    let total = lists
        .iter()
        .try_fold(1usize, |acc, l| acc.checked_mul(l.len()));
    match total {
        Some(n) if n <= MAX_CASES => {}
        _ => {
            return Err(input(format!(
                "[vary]: the product of the axes has more than {MAX_CASES} cases"
            )))
        }
    }
    // Short names from the last segment, unless two axes share it.
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let short: Vec<String> = axes
        .iter()
        .map(|(k, _)| {
            let l = last(k);
            if axes.iter().filter(|(k2, _)| last(k2) == l).count() > 1 {
                k.clone()
            } else {
                l
            }
        })
        .collect();
    let mut cases = Vec::new();
    let mut idx = vec![0usize; lists.len()];
    loop {
        let mut overrides = Vec::new();
        let mut name = Vec::new();
        let mut label = Vec::new();
        for (a, &i) in idx.iter().enumerate() {
            let v = lists[a][i].clone();
            name.push(format!("{}={}", short[a], name_value(&v)));
            label.push(format!("{} = {}", short[a], cell(&v)));
            overrides.push((axes[a].0.clone(), v));
        }
        let name = name.join(",");
        // The name is a folder name: the same limit as a [[case]]'s own.
        check_name(&name).map_err(|e| {
            input(format!(
                "[vary]: case {name:.60}…: {e}; shorten the values or give the cases as [[case]] tables with a name each"
            ))
        })?;
        if cases.iter().any(|c: &Draft| c.name == name) {
            return Err(input(format!(
                "[vary]: case {name} comes twice (a value is repeated on an axis)"
            )));
        }
        cases.push(draft(name, label.join(", "), overrides));
        // Odometer: the last axis turns fastest.
        let mut a = lists.len();
        loop {
            if a == 0 {
                let varied = axes.into_iter().map(|(k, _)| k).collect();
                return Ok((cases, varied));
            }
            a -= 1;
            idx[a] += 1;
            if idx[a] < lists[a].len() {
                break;
            }
            idx[a] = 0;
        }
    }
}

/// `[[case]]` entries: `name` (required), `set` (overrides), `reference` (values).
fn explicit_cases(a: &[Value]) -> Result<(Vec<Draft>, Vec<String>), SweepError> {
    if a.is_empty() {
        return Err(input("[[case]]: no cases"));
    }
    if a.len() > MAX_CASES {
        return Err(input(format!("[[case]]: more than {MAX_CASES} cases")));
    }
    let mut cases: Vec<Draft> = Vec::new();
    let mut varied: Vec<String> = Vec::new();
    for (i, v) in a.iter().enumerate() {
        let n = i + 1;
        let t = v
            .as_table()
            .ok_or_else(|| input(format!("case {n}: must be a table ([[case]])")))?;
        for k in t.keys() {
            if !["name", "set", "reference"].contains(&k.as_str()) {
                return Err(input(format!(
                    "case {n}: unknown key `{k}`; allowed: name, set (key paths and values), reference"
                )));
            }
        }
        let name = match t.get("name") {
            Some(Value::String(s)) => s.clone(),
            Some(v) => return Err(input(format!("case {n}: name = {v}: must be a string"))),
            None => {
                return Err(input(format!(
                    "case {n}: name: missing (it names the case's folder)"
                )))
            }
        };
        check_name(&name).map_err(|e| input(format!("case {n}: name = \"{name}\": {e}")))?;
        if cases.iter().any(|c| c.name == name) {
            return Err(input(format!("case {n}: name = \"{name}\": used twice")));
        }
        let overrides = match t.get("set") {
            None => Vec::new(),
            Some(Value::Table(s)) => flatten_unique(&format!("case {name}: set"), s)?,
            Some(v) => {
                return Err(input(format!(
                    "case {name}: set = {v}: must be a table of key paths and values"
                )))
            }
        };
        for (k, _) in &overrides {
            if !varied.contains(k) {
                varied.push(k.clone());
            }
        }
        let mut c = draft(name.clone(), name.clone(), overrides);
        match t.get("reference") {
            None => {}
            Some(Value::Table(r)) => {
                for (q, v) in r {
                    check_quantity(&format!("case {name}: reference"), q)?;
                    let x = as_f64(v).ok_or_else(|| {
                        input(format!("case {name}: reference.{q} = {v}: must be a number"))
                    })?;
                    c.reference.push((q.clone(), x));
                }
            }
            Some(v) => {
                return Err(input(format!(
                    "case {name}: reference = {v}: must be a table like {{ mean_resistance_n = 3.2e5 }}"
                )))
            }
        }
        cases.push(c);
    }
    Ok((cases, varied))
}

fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && name != "."
        && name != ".."
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-=,+".contains(c));
    if ok {
        Ok(())
    } else {
        Err("must be 1–100 characters of A–Z a–z 0–9 . _ - = , + (it names a folder)".into())
    }
}

fn check_quantity(what: &str, q: &str) -> Result<(), SweepError> {
    if COMPARABLE.contains(&q) {
        Ok(())
    } else {
        Err(input(format!(
            "{what}: `{q}` is not a result; allowed: {}",
            COMPARABLE.join(", ")
        )))
    }
}

/// `[reference]`: `label` and, per quantity, one number per case in case order.
fn parse_reference(
    v: Option<&Value>,
    cases: &mut [Draft],
) -> Result<(String, Vec<String>), SweepError> {
    let mut label = "reference".to_string();
    let mut quantities = Vec::new();
    let t = match v {
        None => return Ok((label, quantities)),
        Some(Value::Table(t)) => t,
        Some(v) => return Err(input(format!("reference = {v}: must be a table"))),
    };
    for (k, v) in t {
        if k == "label" {
            label = v
                .as_str()
                .ok_or_else(|| input(format!("reference.label = {v}: must be a string")))?
                .to_string();
            continue;
        }
        check_quantity("[reference]", k)?;
        let a = match v {
            Value::Array(a) if a.len() == cases.len() => a,
            _ => {
                return Err(input(format!(
                    "reference.{k} = {v}: must be a list of {} numbers, one per case in order",
                    cases.len()
                )))
            }
        };
        for (c, x) in cases.iter_mut().zip(a) {
            let x =
                as_f64(x).ok_or_else(|| input(format!("reference.{k}: {x} is not a number")))?;
            if c.reference.iter().any(|(q, _)| q == k) {
                return Err(input(format!(
                    "reference.{k}: case {} has its own reference.{k}; give one of them",
                    c.name
                )));
            }
            c.reference.push((k.clone(), x));
        }
        quantities.push(k.clone());
    }
    Ok((label, quantities))
}

/// `fit = "key"`, `[fit]` or `[[fit]]` with `x`, `y` (default mean_resistance_n), `x_power`
/// (default 1), `reference_slope` + `reference_intercept`, `reference_label`.
fn parse_fits(
    v: Option<&Value>,
    varied: &[String],
    cases: &[Case],
) -> Result<Vec<FitSpec>, SweepError> {
    let items: Vec<Value> = match v {
        None => return Ok(Vec::new()),
        Some(Value::Array(a)) => a.clone(),
        Some(other) => vec![other.clone()],
    };
    let mut fits = Vec::new();
    for item in items {
        let mut f = FitSpec {
            x: String::new(),
            y: "mean_resistance_n".into(),
            x_power: 1.0,
            reference: None,
            reference_label: "reference fit".into(),
        };
        match &item {
            Value::String(s) => f.x = s.clone(),
            Value::Table(t) => {
                let (mut slope, mut intercept) = (None, None);
                for (k, v) in t {
                    let num = || {
                        as_f64(v)
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| input(format!("fit.{k} = {v}: must be a number")))
                    };
                    match k.as_str() {
                        "x" => {
                            f.x = v
                                .as_str()
                                .ok_or_else(|| input(format!("fit.x = {v}: must be a key path")))?
                                .to_string()
                        }
                        "y" => {
                            let y = v.as_str().ok_or_else(|| {
                                input(format!("fit.y = {v}: must be a result name"))
                            })?;
                            check_quantity("fit.y", y)?;
                            f.y = y.to_string();
                        }
                        "x_power" => {
                            let p = num()?;
                            if p == 0.0 {
                                return Err(input("fit.x_power = 0: must be non-zero"));
                            }
                            f.x_power = p;
                        }
                        "reference_slope" => slope = Some(num()?),
                        "reference_intercept" => intercept = Some(num()?),
                        "reference_label" => {
                            f.reference_label = v
                                .as_str()
                                .ok_or_else(|| {
                                    input(format!("fit.reference_label = {v}: must be a string"))
                                })?
                                .to_string()
                        }
                        _ => {
                            return Err(input(format!(
                                "fit: unknown key `{k}`; allowed: x, y, x_power, reference_slope, reference_intercept, reference_label"
                            )))
                        }
                    }
                }
                f.reference = match (slope, intercept) {
                    (Some(a), Some(b)) => Some((a, b)),
                    (None, None) => None,
                    _ => {
                        return Err(input(
                            "fit: give reference_slope and reference_intercept together",
                        ))
                    }
                };
            }
            other => {
                return Err(input(format!(
                    "fit = {other}: must be a key path or a table with x = \"key.path\""
                )))
            }
        }
        let i = varied.iter().position(|k| *k == f.x).ok_or_else(|| {
            input(format!(
                "fit.x = \"{}\": must be a varied key ({})",
                f.x,
                varied.join(", ")
            ))
        })?;
        for c in cases {
            let x = c.values[i].as_ref().and_then(as_f64);
            let ok = x.is_some_and(|x| x.powf(f.x_power).is_finite());
            if !ok {
                return Err(input(format!(
                    "fit.x = \"{}\": case {} has {} there, not a number{}",
                    f.x,
                    c.name,
                    c.values[i]
                        .as_ref()
                        .map(cell)
                        .unwrap_or_else(|| "nothing".into()),
                    if f.x_power != 1.0 {
                        " whose x_power is finite"
                    } else {
                        ""
                    }
                )));
            }
        }
        fits.push(f);
    }
    Ok(fits)
}

pub(super) fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A value as a table cell: numbers in shortest round-trip form, strings bare, others as TOML.
pub(super) fn cell(v: &Value) -> String {
    match v {
        Value::Float(x) => num(*x),
        Value::Integer(i) => i.to_string(),
        Value::String(s) => s.clone(),
        Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// A value as part of a folder name (characters outside the allowed set become `_`).
fn name_value(v: &Value) -> String {
    let text = match v {
        // 1.8e9 rather than 1800000000: moduli and strengths in Pa stay readable.
        Value::Float(x) if x.abs() >= 1e5 => format!("{x:e}"),
        other => cell(other),
    };
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

pub(super) fn num(x: f64) -> String {
    let mut s = String::new();
    push_shortest(&mut s, x, x.abs());
    s
}
