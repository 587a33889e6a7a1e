//! The command line: bad input exits with code 2, names the key, value and range, and writes
//! nothing; results are never overwritten without --overwrite.
use std::process::Command;

fn icepd(args: &[&str], cwd: &std::path::Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_icepd"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("icepd runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("icepd-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn bad_specimen_flag_exits_2_and_names_it() {
    let d = scratch("spec");
    let (code, _, err) = icepd(
        &["specimen", "--load", "tension", "--dx", "-1", "--out", "o"],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("dx") && err.contains("-1"), "{err}");
    assert!(!d.join("o").exists(), "nothing may be written");
}

#[test]
fn bad_scenario_exits_2_names_the_key_and_writes_nothing() {
    let d = scratch("scen");
    let text = icepd_cli::cmd_run::DEMO_TOML.replace("thickness_m = 0.75", "thickness_m = 0.0");
    std::fs::write(d.join("bad.toml"), text).unwrap();
    let (code, _, err) = icepd(&["run", "bad.toml", "--out", "o"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("ice.thickness_m"),
        "{err}"
    );
    assert!(!d.join("o").exists());
    let text = icepd_cli::cmd_run::DEMO_TOML.replace("[run]", "[run]\nduraton_s = 3");
    std::fs::write(d.join("typo.toml"), text).unwrap();
    let (code, _, err) = icepd(&["check", "typo.toml"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("duraton_s"), "{err}");
}

#[test]
fn lindqvist_json_reproduces_table5() {
    let d = scratch("lq");
    let (code, out, err) = icepd(
        &[
            "lindqvist",
            "--thickness",
            "0.5",
            "--speed-kn",
            "3",
            "--json",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    let r = v["r_n"].as_f64().unwrap();
    assert!((r / 386_801.37 - 1.0).abs() < 0.005, "R = {r}");
}

#[test]
fn results_are_not_overwritten_without_the_flag() {
    let d = scratch("ow");
    std::fs::create_dir_all(d.join("o")).unwrap();
    std::fs::write(d.join("o/summary.json"), "{}").unwrap();
    let (code, _, err) = icepd(
        &[
            "specimen", "--load", "tension", "--dx", "0.0175", "--out", "o",
        ],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--overwrite"), "{err}");
    assert_eq!(
        std::fs::read_to_string(d.join("o/summary.json")).unwrap(),
        "{}"
    );
    let (code, out, err) = icepd(
        &[
            "specimen",
            "--load",
            "tension",
            "--dx",
            "0.0175",
            "--out",
            "o",
            "--overwrite",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("critical load"), "{out}");
}
