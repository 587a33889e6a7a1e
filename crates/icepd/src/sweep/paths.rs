//! Key paths on TOML tables: the overrides of a sweep case and of `--set KEY=VALUE`.

use super::*;

/// Sets `path` (dot-separated) in `root` to `value`, creating intermediate tables. Errors if a
/// segment on the way holds a value that is not a table.
pub fn set_path(root: &mut Table, path: &str, value: Value) -> Result<(), String> {
    let segs = split_path(path)?;
    let (last, parents) = segs.split_last().ok_or("empty key path")?;
    let mut t = root;
    for (i, seg) in parents.iter().enumerate() {
        let entry = t
            .entry(seg.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        t = match entry {
            Value::Table(inner) => inner,
            other => {
                return Err(format!(
                    "{}: is a {}, not a table, so it has no key `{}`",
                    segs[..=i].join("."),
                    other.type_str(),
                    segs[i + 1]
                ))
            }
        };
    }
    t.insert(last.to_string(), value);
    Ok(())
}

/// The value at `path`, if every segment exists.
pub fn get_path<'a>(root: &'a Table, path: &str) -> Option<&'a Value> {
    let segs = split_path(path).ok()?;
    let (last, parents) = segs.split_last()?;
    let mut t = root;
    for seg in parents {
        t = t.get(*seg)?.as_table()?;
    }
    t.get(*last)
}

/// Removes `path`; returns the removed value.
pub fn remove_path(root: &mut Table, path: &str) -> Option<Value> {
    let segs = split_path(path).ok()?;
    let (last, parents) = segs.split_last()?;
    let mut t = root;
    for seg in parents {
        t = t.get_mut(*seg)?.as_table_mut()?;
    }
    t.remove(*last)
}

/// `KEY=VALUE` (the command line's `--set`): the value read as TOML (a number, a boolean, a
/// quoted string, an array), a bare word as a string.
pub fn parse_setting(arg: &str) -> Result<(String, Value), String> {
    let Some((key, value)) = arg.split_once('=') else {
        return Err(format!(
            "--set {arg}: expected KEY=VALUE, e.g. --set ice.layers=2"
        ));
    };
    let (key, value) = (key.trim(), value.trim());
    split_path(key).map_err(|e| format!("--set {arg}: {e}"))?;
    let parsed = format!("v = {value}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(value.to_string()));
    Ok((key.to_string(), parsed))
}

pub(super) fn split_path(path: &str) -> Result<Vec<&str>, String> {
    let segs: Vec<&str> = path.split('.').collect();
    if segs.iter().any(|s| s.is_empty()) {
        return Err(format!("`{path}`: not a key path (empty segment)"));
    }
    Ok(segs)
}

/// Flattens a table into (key path, leaf value) pairs: nested tables (TOML's dotted keys) and
/// quoted keys holding dots both become dot-separated paths; arrays are leaves.
pub(super) fn flatten(prefix: &str, t: &Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(inner) => flatten(&path, inner, out),
            _ => out.push((path, v.clone())),
        }
    }
}

pub(super) fn flatten_unique(what: &str, t: &Table) -> Result<Vec<(String, Value)>, SweepError> {
    let mut out = Vec::new();
    flatten("", t, &mut out);
    for (i, (k, _)) in out.iter().enumerate() {
        if out[..i].iter().any(|(k2, _)| k2 == k) {
            return Err(input(format!("{what}: key path {k} is given twice")));
        }
        split_path(k).map_err(|e| input(format!("{what}: {e}")))?;
    }
    Ok(out)
}

/// Reads a scenario from `base` with `overrides` applied in order, and validates it. Errors
/// name the key path: unknown paths are rejected (scenario keys are `deny_unknown_fields`).
pub fn scenario_with(base: &Table, overrides: &[(String, Value)]) -> Result<Scenario, String> {
    let mut t = base.clone();
    for (k, v) in overrides {
        set_path(&mut t, k, v.clone()).map_err(|e| format!("{k} = {v}: {e}"))?;
    }
    let s: Scenario = Value::Table(t)
        .try_into()
        .map_err(|e: toml::de::Error| describe_de_error(&e, overrides))?;
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}

/// A scenario from its TOML `text` with `KEY=VALUE` settings (the command line's `--set`,
/// [`parse_setting`]) applied in order, validated; errors name the key path. The settings were
/// typed in `dir` (the working directory): a relative mesh file among them is taken from there
/// ([`crate::scenario::anchor_setting`]).
pub fn scenario_with_settings(
    text: &str,
    settings: &[String],
    dir: &std::path::Path,
) -> Result<Scenario, String> {
    let base: Table = text.parse().map_err(|e: toml::de::Error| e.to_string())?;
    let overrides = settings
        .iter()
        .map(|a| parse_setting(a).map(|kv| crate::scenario::anchor_setting(kv, dir)))
        .collect::<Result<Vec<_>, _>>()?;
    scenario_with(&base, &overrides)
}

/// Turns a deserialisation error into "path = value: what is wrong". toml reports the table
/// the error is in on a line "in `a.b`"; an unknown field is then `a.b.<field>`.
fn describe_de_error(e: &toml::de::Error, overrides: &[(String, Value)]) -> String {
    let msg = e.message().trim();
    let shown = e.to_string();
    let parent = shown
        .lines()
        .find_map(|l| l.trim().strip_prefix("in `")?.strip_suffix('`'))
        .map(str::to_string);
    let joined = |field: &str| match &parent {
        Some(p) => format!("{p}.{field}"),
        None => field.to_string(),
    };
    let field = msg
        .strip_prefix("unknown field `")
        .and_then(|r| r.split('`').next());
    let (path, unknown) = match field {
        Some(f) => (joined(f), true),
        None => (parent.clone().unwrap_or_default(), false),
    };
    let culprit = overrides
        .iter()
        .find(|(k, _)| !path.is_empty() && (*k == path || k.starts_with(&format!("{path}."))));
    match (culprit, unknown) {
        (Some((k, v)), true) => {
            format!("{k} = {v}: unknown key path: the scenario has no key {path} ({msg})")
        }
        (None, true) => format!("{path}: unknown key ({msg})"),
        (Some((k, v)), false) => format!("{k} = {v}: {msg}"),
        (None, false) if !path.is_empty() => format!("{path}: {msg}"),
        (None, false) => msg.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_settings() {
        assert_eq!(
            parse_setting("ice.layers=2").unwrap(),
            ("ice.layers".to_string(), Value::Integer(2))
        );
        assert_eq!(
            parse_setting(" run.vtk = false ").unwrap().1,
            Value::Boolean(false)
        );
        assert_eq!(
            parse_setting("contact.structure_model=surface").unwrap().1,
            Value::String("surface".into())
        );
        assert!(parse_setting("ice.layers").is_err());
        assert!(parse_setting("=2").is_err());
        assert!(parse_setting("ice..layers=2").is_err());
    }

    #[test]
    fn set_get_remove_paths() {
        let mut t: Table = "[ice]\nthickness_m = 0.5\n".parse().unwrap();
        set_path(&mut t, "ice.thickness_m", Value::Float(0.75)).unwrap();
        set_path(&mut t, "run.duration_s", Value::Integer(3)).unwrap();
        assert_eq!(get_path(&t, "ice.thickness_m"), Some(&Value::Float(0.75)));
        assert_eq!(get_path(&t, "run.duration_s"), Some(&Value::Integer(3)));
        let e = set_path(&mut t, "ice.thickness_m.x", Value::Integer(1)).unwrap_err();
        assert!(
            e.contains("ice.thickness_m") && e.contains("not a table"),
            "{e}"
        );
        assert!(set_path(&mut t, "ice..x", Value::Integer(1)).is_err());
        assert_eq!(
            remove_path(&mut t, "ice.thickness_m"),
            Some(Value::Float(0.75))
        );
        assert_eq!(get_path(&t, "ice.thickness_m"), None);
        assert_eq!(remove_path(&mut t, "nope.x"), None);
    }
}
