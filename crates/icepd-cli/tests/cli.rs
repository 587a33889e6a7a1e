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
fn specimen_takes_the_ice_from_its_flags() {
    let d = scratch("spec-ice");
    // A strength is converted at the modulus given: s0c = 4.5 MPa / 3 GPa = 0.0015.
    let (code, _, err) = icepd(
        &[
            "specimen",
            "--load",
            "compression",
            "--dx",
            "0.0175",
            "--youngs-modulus",
            "3e9",
            "--compressive-strength",
            "4.5e6",
            "--critical-stretch-tension",
            "0.0004",
            "--out",
            "o",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    let m = &s["material"];
    assert_eq!(m["youngs_modulus"].as_f64(), Some(3e9), "{m}");
    assert!(
        (m["s0_compression"].as_f64().unwrap() - 0.0015).abs() < 1e-15,
        "{m}"
    );
    assert_eq!(m["s0_tension"].as_f64(), Some(0.0004), "{m}");
    // Out of range: exit 2, the flag and the value named, nothing written.
    for (flag, value, named) in [
        (
            "--critical-stretch-compression",
            "0.2",
            "critical-stretch-compression = 0.2",
        ),
        (
            "--compressive-strength",
            "1e12",
            "--compressive-strength = 1000000000000",
        ),
        ("--youngs-modulus", "-1", "youngs-modulus = -1"),
    ] {
        let (code, _, err) = icepd(
            &[
                "specimen",
                "--load",
                "compression",
                flag,
                value,
                "--out",
                "bad",
            ],
            &d,
        );
        assert_eq!(code, 2, "{flag} {value}: {err}");
        assert!(err.contains(named) && err.contains("must be in"), "{err}");
        assert!(!d.join("bad").exists(), "nothing may be written");
    }
    // A stretch and the strength it would come from are one setting: clap refuses both.
    let (code, _, err) = icepd(
        &[
            "specimen",
            "--load",
            "compression",
            "--critical-stretch-compression",
            "0.003",
            "--compressive-strength",
            "5e6",
        ],
        &d,
    );
    assert_eq!(code, 2, "{err}");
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
    std::fs::write(d.join("o/force_displacement.csv"), "").unwrap();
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

/// The demo scenario with one piece of text replaced (first occurrence).
fn demo_with(from: &str, to: &str) -> String {
    let demo = icepd_cli::cmd_run::DEMO_TOML;
    assert!(demo.contains(from), "{from}");
    demo.replacen(from, to, 1)
}

#[test]
fn every_bad_input_exits_2_naming_file_line_value_and_range_and_writes_nothing() {
    let d = scratch("gaps");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "thickness_m = 0.75",
            "thickness_m = nan",
            &["ice.thickness_m", "NaN", "> 0"],
        ),
        (
            "thickness_m = 0.75",
            "thickness_m = -1",
            &["ice.thickness_m", "-1", "> 0"],
        ),
        (
            "\nlayers = 3",
            "\nlayers = 1",
            &["ice.layers", "1", "2..=64"],
        ),
        (
            "\nlayers = 3",
            "\nlayers = 3\nhorizon_ratio = 0.9",
            &["ice.horizon_ratio", "0.9", "must be in [1, 6]"],
        ),
        (
            "start_gap_m = 0.1",
            "start_gap_m = -1",
            &["structure.start_gap_m", "inside the ice"],
        ),
        (
            "speed_kn = 3.0",
            "speed_kn = 0",
            &["structure.speed_kn", "0", "(0, 50)"],
        ),
        (
            "load_every = 20",
            "load_every = 0",
            &["run.load_every", "≥ 1"],
        ),
        ("\nlayers = 3", "\nlayers = = 3", &["column"]),
        (
            "boundary_layers = 3",
            "boundary_layers = 20",
            &[
                "ice.boundary_layers",
                "20",
                "min(nx, ny) = 40",
                "at most 19",
            ],
        ),
        (
            "gravity = 9.81\n",
            "gravity = 9.81\n\n[contact]\nfriction = 1.5",
            &["contact.friction", "1.5", "[0, 1]"],
        ),
        (
            "gravity = 9.81\n",
            "gravity = 9.81\n\n[contact]\ncrushing_pressure_pa = -1",
            &["contact.crushing_pressure_pa", "-1", "[0, 1e9]"],
        ),
        (
            "length_m = 50.0",
            "length_m = 50.0\npoisson = -0.2",
            &["ship.poisson", "-0.2", "[0, 0.5)"],
        ),
        (
            "length_m = 50.0",
            "length_m = 50.0\nfriction = 1.2",
            &["ship.friction", "1.2", "cos φ / sin β"],
        ),
    ];
    for (k, (from, to, expect)) in cases.iter().enumerate() {
        let text = demo_with(from, to);
        let file = format!("bad{k}.toml");
        std::fs::write(d.join(&file), &text).unwrap();
        let line = text
            .lines()
            .position(|l| to.lines().last().is_some_and(|t| l == t.trim()))
            .unwrap()
            + 1;
        for cmd in ["run", "check"] {
            let (code, _, err) = icepd(
                &[cmd, &file, "--out", "o"][..if cmd == "run" { 4 } else { 2 }],
                &d,
            );
            assert_eq!(code, 2, "{cmd} {to}: {err}");
            assert!(err.contains(&file), "{to}: no file name in {err}");
            assert!(
                err.contains(&format!("line {line}")),
                "{to}: no line {line} in {err}"
            );
            for e in *expect {
                assert!(err.contains(e), "{to}: {e:?} missing in {err}");
            }
        }
        assert!(!d.join("o").exists(), "{to}: nothing may be written");
    }
}

#[test]
fn time_step_above_the_stable_limit_needs_force() {
    let d = scratch("dt");
    std::fs::write(d.join("dt.toml"), demo_with("[run]", "[run]\ndt_s = 1e-3")).unwrap();
    let (code, _, err) = icepd(&["run", "dt.toml", "--out", "o"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("run.dt_s") && err.contains("stable limit") && err.contains("--force"),
        "{err}"
    );
    assert!(!d.join("o").exists());
    let (code, _, err) = icepd(&["check", "dt.toml"], &d);
    assert_eq!(code, 2, "{err}");
    let (code, out, err) = icepd(&["check", "dt.toml", "--force"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("stable limit"), "{out}");
}

#[test]
fn memory_estimate_above_the_machines_ram_needs_force() {
    let d = scratch("mem");
    let total = icepd::record::machine_memory_bytes().expect("/proc/meminfo");
    // About twice the machine's memory at ~200 bytes per particle, dx = 0.25 m, 3 layers.
    let side = ((2.0 * total as f64 / 200.0 / 3.0).sqrt() * 0.25).ceil();
    let text = demo_with("length_m = 10.0", &format!("length_m = {side}")).replacen(
        "width_m = 14.0",
        &format!("width_m = {side}"),
        1,
    );
    std::fs::write(d.join("big.toml"), text).unwrap();
    let t0 = std::time::Instant::now();
    for args in [
        &["check", "big.toml"][..],
        &["run", "big.toml", "--out", "o"],
    ] {
        let (code, _, err) = icepd(args, &d);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("big.toml") && err.contains("memory estimate") && err.contains("--force"),
            "{err}"
        );
    }
    assert!(t0.elapsed().as_secs() < 10, "refused before allocating");
    assert!(!d.join("o").exists());
}

#[test]
fn any_trace_of_a_run_protects_its_folder() {
    let d = scratch("marker");
    for m in ["run.json", "checkpoint.bin", "ice_load.csv"] {
        let o = d.join(format!("o-{m}"));
        std::fs::create_dir_all(&o).unwrap();
        std::fs::write(o.join(m), "x").unwrap();
        let (code, _, err) = icepd(&["run", "--out", o.to_str().unwrap()], &d);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(m) && err.contains("--overwrite") && err.contains("--resume"),
            "{err}"
        );
        assert_eq!(std::fs::read_to_string(o.join(m)).unwrap(), "x");
    }
    let (code, _, err) = icepd(&["run", "--resume", "nowhere"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no checkpoint"), "{err}");
}

/// A coarse scenario of a few seconds' wall time.
fn coarse(duration: f64, extra: &str) -> String {
    format!(
        r#"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.6
layers = 3
[structure]
speed_m_per_s = 3.0
start_gap_m = 0.0
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.8
height_m = 4.0
[run]
duration_s = {duration}
load_every = 10
log_every = 100000
snapshot_interval_s = 0.05
images = false
{extra}
"#
    )
}

fn csv_rows(p: &std::path::Path) -> usize {
    std::fs::read_to_string(p).map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// Starts `icepd run …`, waits until ice_load.csv has more than `rows` rows, sends `signal`.
fn run_and_signal(d: &std::path::Path, args: &[&str], rows: usize, signal: &str) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_icepd"))
        .args(args)
        .current_dir(d)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while csv_rows(&d.join("o/ice_load.csv")) <= rows {
        assert!(t0.elapsed().as_secs() < 120, "the run did not progress");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the signal"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let ok = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn sigterm_and_sigint_checkpoint_and_resume_writes_an_identical_csv() {
    let d = scratch("signal");
    std::fs::write(d.join("s.toml"), coarse(0.3, "")).unwrap();
    let (code, _, err) = icepd(&["run", "s.toml", "--out", "whole"], &d);
    assert_eq!(code, 0, "{err}");
    // The energy budget's history ends where summary.json's budget is, and is drawn.
    let energy = std::fs::read_to_string(d.join("whole/energy.csv")).unwrap();
    let last: Vec<f64> = energy
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("whole/summary.json")).unwrap())
            .unwrap();
    assert!(energy.lines().count() > 2 && last.len() == 19, "{energy}");
    let work = summary["energy"]["structure_work_j"].as_f64().unwrap();
    assert!((last[2] / work - 1.0).abs() < 1e-12, "{energy}");
    assert!(d.join("whole/plots/energy.png").is_file());

    let (code, err) = run_and_signal(&d, &["run", "s.toml", "--out", "o"], 5, "-TERM");
    assert_eq!(code, 130, "{err}");
    assert!(
        err.contains("checkpoint") && err.contains("--resume o"),
        "{err}"
    );
    assert!(d.join("o/checkpoint.bin").is_file());
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/run.json")).unwrap()).unwrap();
    assert_eq!(rec["status"], "interrupted");
    // The CSV and the .pvd are valid as left: whole rows, every listed frame present.
    let csv = std::fs::read_to_string(d.join("o/ice_load.csv")).unwrap();
    assert!(csv.ends_with('\n') && csv.lines().skip(1).all(|l| l.split(',').count() == 10));
    let pvd = std::fs::read_to_string(d.join("o/vtk/ice.pvd")).unwrap();
    assert!(pvd.trim_end().ends_with("</VTKFile>"), "{pvd}");
    for f in pvd.split("file=\"").skip(1) {
        let f = f.split('"').next().unwrap();
        assert!(d.join("o/vtk").join(f).is_file(), "{f} listed but missing");
    }

    // A changed scenario is refused, naming the key.
    std::fs::write(
        d.join("changed.toml"),
        coarse(0.3, "").replace("speed_m_per_s = 3.0", "speed_m_per_s = 3.5"),
    )
    .unwrap();
    let (code, _, err) = icepd(&["run", "changed.toml", "--resume", "o"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("structure.speed_m_per_s"), "{err}");
    // The checkpoint cadence may change.
    let before = csv_rows(&d.join("o/ice_load.csv"));
    let (code, err) = run_and_signal(
        &d,
        &["run", "--resume", "o", "--checkpoint-every-steps", "50"],
        before + 5,
        "-INT",
    );
    assert_eq!(code, 130, "{err}");
    let (code, out, err) = icepd(&["run", "--resume", "o"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("mean resistance"), "{out}");
    assert_eq!(
        std::fs::read(d.join("whole/ice_load.csv")).unwrap(),
        std::fs::read(d.join("o/ice_load.csv")).unwrap(),
        "the resumed run's ice_load.csv differs from the uninterrupted one"
    );
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/run.json")).unwrap()).unwrap();
    assert_eq!(rec["status"], "completed");
    assert_eq!(rec["segments"].as_array().unwrap().len(), 3);
    assert!(rec["git_commit"].as_str().is_some_and(|c| !c.is_empty()));
    assert!(rec["segments"][1]["command_line"]
        .as_str()
        .unwrap()
        .contains("--resume o"));
    for k in [
        "version",
        "threads",
        "start_utc",
        "end_utc",
        "wall_s",
        "peak_memory_bytes",
    ] {
        assert!(!rec[k].is_null(), "run.json lacks {k}");
    }
    let (code, _, err) = icepd(&["run", "--resume", "o"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("complete"), "{err}");
}

#[test]
fn blow_up_exits_nonzero_with_a_diagnostic() {
    let d = scratch("blow");
    // Six times the stable step (about 9e-5 s for this lattice).
    std::fs::write(
        d.join("b.toml"),
        coarse(0.05, "dt_s = 5.4e-4\ncheckpoint_every_steps = 3"),
    )
    .unwrap();
    let (code, _, err) = icepd(&["run", "b.toml", "--out", "o"], &d);
    assert_eq!(code, 2, "without --force: {err}");
    let (code, _, err) = icepd(&["run", "b.toml", "--out", "o", "--force"], &d);
    assert_eq!(code, 1, "{err}");
    for s in [
        "blew up at step",
        "particle",
        "likely cause",
        "stable limit",
        "checkpoint (step",
    ] {
        assert!(err.contains(s), "{s:?} missing in {err}");
    }
    assert!(
        d.join("o/checkpoint.bin").is_file(),
        "the last good checkpoint is kept"
    );
}

#[test]
fn sweep_with_an_unknown_key_path_exits_2_names_it_and_writes_nothing() {
    let d = scratch("sweep");
    std::fs::create_dir_all(d.join("scenarios")).unwrap();
    std::fs::write(d.join("scenarios/base.toml"), icepd_cli::cmd_run::DEMO_TOML).unwrap();
    std::fs::write(
        d.join("bad.toml"),
        "base = \"scenarios/base.toml\"\n[vary]\nice.thicknes_m = [0.5, 0.75]\n",
    )
    .unwrap();
    let (code, _, err) = icepd(&["sweep", "bad.toml", "--out", "o"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("ice.thicknes_m") && err.contains("0.5"),
        "{err}"
    );
    assert!(!d.join("o").exists(), "nothing may be written");
    // A valid sweep with a bad --jobs also exits 2 before writing anything.
    std::fs::write(
        d.join("ok.toml"),
        "base = \"scenarios/base.toml\"\n[vary]\nice.thickness_m = [0.5, 0.75]\n",
    )
    .unwrap();
    let (code, _, err) = icepd(&["sweep", "ok.toml", "--out", "o", "--jobs", "0"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--jobs 0"), "{err}");
    assert!(!d.join("o").exists(), "nothing may be written");
    // --check lists the cases with their resolution and runs nothing.
    let check = |only: &[&str]| {
        let args = [&["sweep", "ok.toml", "--out", "o", "--check"], only].concat();
        icepd(&args, &d)
    };
    let (code, out, err) = check(&[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("thickness_m=0.5") && out.contains("thickness_m=0.75"),
        "{out}"
    );
    assert!(
        out.contains("to run: 2 case(s), estimated wall time"),
        "{out}"
    );
    let (code, out, err) = check(&["--case", "thickness_m=0.75"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("to run: 1 case(s)"), "{out}");
    let (code, _, err) = check(&["--case", "thickness_m=9"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--case thickness_m=9: no such case"), "{err}");
    // --tables-only runs nothing, so it takes no --case.
    let (code, _, err) = icepd(
        &[
            "sweep",
            "ok.toml",
            "--out",
            "o",
            "--tables-only",
            "--case",
            "thickness_m=0.5",
        ],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--tables-only") && err.contains("--case"),
        "{err}"
    );
    assert!(!d.join("o").exists());
}

#[test]
fn shipped_scenarios_are_valid() {
    use icepd::bodies::ShapeConfig;
    use icepd::scenario::Scenario;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut names = Vec::new();
    for e in std::fs::read_dir(root.join("scenarios")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let text = std::fs::read_to_string(&p).unwrap();
            Scenario::from_toml(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            names.push(p.file_name().unwrap().to_string_lossy().into_owned());
        }
    }
    names.sort();
    assert_eq!(
        names,
        [
            "compliant-cylinder.toml",
            "cone-level-ice.toml",
            "demo.toml",
            "icepd-5.1-level-ice.toml",
            "paper-4.2-ice-16m.toml",
            "paper-5.1-level-ice.toml"
        ]
    );
    // The compliant pile is the one its comment describes: 200 t at 2 Hz, 2% damping.
    let text = std::fs::read_to_string(root.join("scenarios/compliant-cylinder.toml")).unwrap();
    let m = Scenario::from_toml(&text).unwrap().structure.mount.unwrap();
    assert_eq!(
        (m.mass_kg, m.natural_frequency_hz, m.damping_ratio),
        (2.0e5, 2.0, 0.02)
    );
    // The cone is the one its comment and `icepd croasdale --cone-diameter 4 --slope-deg 45
    // --friction 0.15` describe, in a sheet reaching 3 plate lengths to each side of it.
    let text = std::fs::read_to_string(root.join("scenarios/cone-level-ice.toml")).unwrap();
    let s = Scenario::from_toml(&text).unwrap();
    let ShapeConfig::Cone(c) = &s.structure.shape else {
        panic!("not a cone: {:?}", s.structure.shape)
    };
    let slope = (c.height_m / (c.base_radius_m - c.top_radius_m))
        .atan()
        .to_degrees();
    assert!((slope - 45.0).abs() < 1e-9, "{slope}");
    let waterline_radius =
        c.base_radius_m - (c.base_radius_m - c.top_radius_m) * c.waterline_z_m / c.height_m;
    assert!((waterline_radius - 2.0).abs() < 1e-12);
    assert_eq!(s.contact.friction, 0.15);
    let formula = icepd::empirical::croasdale_cone(&icepd::empirical::ConeInput {
        thickness_m: s.ice.thickness_m,
        youngs_modulus_pa: s.ice.youngs_modulus_pa,
        flexural_strength_pa: s.ice.youngs_modulus_pa * s.ice.s0_tension(),
        ..icepd::empirical::ConeInput::default()
    });
    assert!(s.ice.width_m / 2.0 - waterline_radius > 3.0 * formula.characteristic_length_m);
}

#[test]
fn shipped_sweeps_are_valid() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut n = 0;
    for e in std::fs::read_dir(root.join("sweeps")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = icepd::sweep::Sweep::load(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(s.cases.len() >= 3, "{}", p.display());
            n += 1;
        }
    }
    assert_eq!(
        n, 12,
        "the paper's five studies, Case II read with both strengths held, Case III with one critical stretch, thickness and speed with the full model, the scatter ensemble, the compliant cylinder's drift speeds, broken ice"
    );
    let load = |f: &str| icepd::sweep::Sweep::load(&root.join("sweeps").join(f)).unwrap();
    // Broken ice: the level sheet first, then floes from large to small, each a field on the
    // 5.1 sheet at the coarse pass.
    let broken = load("icepd-broken-ice.toml");
    let sizes: Vec<Option<f64>> = broken
        .cases
        .iter()
        .map(|c| c.scenario.ice.floes.as_ref().map(|f| f.mean_size_m))
        .collect();
    assert_eq!(sizes, [None, Some(8.0), Some(4.0), Some(2.0)]);
    assert!(broken.cases.iter().all(|c| c.scenario.ice.layers == 2));
    // The scatter ensemble: eight cases of one physics at the coarse pass, the track moved
    // across half a lattice spacing (0.125 m), the first the paper's 5.1 case itself.
    let scatter = load("icepd-scatter-track-offset.toml");
    let offsets: Vec<f64> = scatter
        .cases
        .iter()
        .map(|c| c.scenario.structure.track_offset_m)
        .collect();
    assert_eq!(offsets.len(), 8);
    assert_eq!(offsets[0], 0.0);
    assert!(offsets.iter().all(|o| o.abs() <= 0.125), "{offsets:?}");
    for c in &scatter.cases {
        assert_eq!(c.scenario.ice.layers, 2);
        let mut sc = c.scenario.clone();
        sc.structure.track_offset_m = 0.0;
        assert!(sc.same_run_as(&scatter.cases[0].scenario), "{}", c.name);
    }
    // The full-model sweeps vary the same keys over the full model's base.
    for (full, published) in [
        ("icepd-5.2-thickness.toml", "paper-5.2-thickness.toml"),
        ("icepd-5.3-speed.toml", "paper-5.3-speed.toml"),
    ] {
        let (f, p) = (load(full), load(published));
        assert!(
            f.base.ends_with("scenarios/icepd-5.1-level-ice.toml"),
            "{full}"
        );
        assert_eq!(f.varied, p.varied, "{full}");
        for (a, b) in f.cases.iter().zip(&p.cases) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.scenario.ice.thickness_m, b.scenario.ice.thickness_m);
            assert_eq!(a.scenario.structure.speed_kn, b.scenario.structure.speed_kn);
            assert_eq!(a.scenario.run.duration_s, b.scenario.run.duration_s);
            assert_eq!(a.scenario.contact.crushing_pressure_pa, 1.0e6, "{full}");
        }
    }
    // 4 layers through the thickness: dx = h/4.
    let t = load("paper-5.2-thickness.toml");
    let dx: Vec<f64> = t.cases.iter().map(|c| c.scenario.dx()).collect();
    assert_eq!(dx, [0.125, 0.1875, 0.25]);
    let sp = load("paper-5.3-speed.toml");
    let kn: Vec<f64> = sp
        .cases
        .iter()
        .map(|c| c.scenario.structure.speed_kn.unwrap())
        .collect();
    assert_eq!(kn, [3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
    // Case I holds the stretches; Case II holds σc = E·s0c = 5.3 MPa; Case III varies it.
    for c in &load("paper-5.4-case1-modulus.toml").cases {
        assert_eq!(c.scenario.ice.s0_compression(), 0.003133);
    }
    let c2 = load("paper-5.4-case2-modulus-fixed-strength.toml");
    assert_eq!(c2.cases.len(), 7);
    for c in &c2.cases {
        let sigma = c.scenario.ice.youngs_modulus_pa * c.scenario.ice.s0_compression();
        assert!((sigma / 5.3e6 - 1.0).abs() < 1e-12, "{}", c.name);
        assert_eq!(c.scenario.ice.s0_tension(), 0.000625);
    }
    // The other reading of Case II: the tensile strength E·s0t held at 1.125 MPa as well.
    let c2b = load("paper-5.4-case2-both-strengths.toml");
    assert_eq!(c2b.cases.len(), 7);
    for c in &c2b.cases {
        let ice = &c.scenario.ice;
        let sigma_c = ice.youngs_modulus_pa * ice.s0_compression();
        let sigma_t = ice.youngs_modulus_pa * ice.s0_tension();
        assert!((sigma_c / 5.3e6 - 1.0).abs() < 1e-12, "{}", c.name);
        assert!((sigma_t / 1.125e6 - 1.0).abs() < 1e-12, "{}", c.name);
    }
    assert!((c2b.cases[6].scenario.ice.s0_tension() - 0.000375).abs() < 1e-15);
    let c3 = load("paper-5.4-case3-compressive-strength.toml");
    assert_eq!(c3.cases.len(), 11);
    assert_eq!(c3.cases[10].scenario.ice.s0_compression(), 6.0e6 / 1.8e9);
    // The one-stretch reading of Case III: both stretches scaled by σc / 5.64 MPa, in the
    // ratio of the paper's 0.000625 to 0.003133, the same cases as the other reading.
    let c3s = load("paper-5.4-case3-one-stretch.toml");
    assert_eq!(c3s.cases.len(), 11);
    for (a, b) in c3s.cases.iter().zip(&c3.cases) {
        assert_eq!(a.name, b.name);
        let (ia, ib) = (&a.scenario.ice, &b.scenario.ice);
        assert!(
            (ia.s0_compression() / ib.s0_compression() - 1.0).abs() < 1e-9,
            "{}",
            a.name
        );
        let ratio = ia.s0_tension() / ia.s0_compression();
        assert!(
            (ratio / (0.000625 / 0.003133) - 1.0).abs() < 1e-6,
            "{}: {ratio}",
            a.name
        );
    }
}

#[test]
fn verify_floating_strip_prints_one_json_object_against_hetenyi() {
    let d = scratch("verify");
    let (code, out, err) = icepd(
        &[
            "verify",
            "floating-strip",
            "--thickness",
            "2",
            "--layers",
            "2",
            "--length",
            "80",
            "--load-n",
            "1e4",
            "--tol",
            "5e-3",
            "--json",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("one JSON object");
    let get = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {v}"));
    let (w, theory, rel, lc) = (
        get("deflection_m"),
        get("theory_m"),
        get("relative_error"),
        get("characteristic_length_m"),
    );
    // Hetényi by hand: k = ρ_w g (water 1035 kg/m³, g = 9.81), b = h = 2 m (the default
    // width), E = 1.8 GPa, 1/β = (4EI/(kb))^¼ = (E h³/(3k))^¼; free–free beam of the modelled
    // length (80 m at dx = 1 m: 81 particles, 81 m).
    let (e, h, k, p) = (1.8e9f64, 2.0f64, 1035.0 * 9.81, 1e4);
    let inv_beta = (e * h.powi(3) / (3.0 * k)).powf(0.25);
    assert!((lc / inv_beta - 1.0).abs() < 1e-12, "{lc} vs {inv_beta}");
    let bl = 81.0 / inv_beta;
    let hetenyi =
        p / (inv_beta * 2.0 * k * h) * (bl.cosh() + bl.cos() + 2.0) / (bl.sinh() + bl.sin());
    assert!(
        (theory / hetenyi - 1.0).abs() < 1e-12,
        "{theory} vs {hetenyi}"
    );
    assert!((rel - (w / theory - 1.0)).abs() < 1e-12);
    assert!(w > 0.0 && rel.abs() < 0.5, "{v}");
    assert_eq!(v["converged"], serde_json::Value::Bool(true), "{v}");
}

#[test]
fn bad_verify_flags_exit_2_and_name_flag_value_and_range() {
    let d = scratch("verify-bad");
    for (args, flag, value, range) in [
        (vec!["--layers", "1"], "--layers", "1", "2..=32"),
        (vec!["--tol", "0"], "--tol", "0", "1e-5"),
        (vec!["--thickness", "-0.5"], "--thickness", "-0.5", "> 0"),
        (vec!["--dx", "0.3"], "--dx", "0.3", "layers"),
        (vec!["--length", "0.5"], "length", "0.5", "need at least"),
    ] {
        let mut a = vec!["verify", "floating-plate"];
        a.extend(args.iter().copied());
        let (code, _, err) = icepd(&a, &d);
        assert_eq!(code, 2, "{a:?}: {err}");
        for s in [flag, value, range] {
            assert!(err.contains(s), "{a:?}: '{s}' not in {err}");
        }
    }
}

#[test]
fn period_reads_a_load_history_and_names_a_missing_column() {
    let d = scratch("period");
    // 12 s sampled every 0.01 s: a 3 s oscillation on a rising resistance.
    let mut csv = String::from("t_s,fx_n,resistance_n\n");
    for i in 0..1200 {
        let t = 0.01 * i as f64;
        let r = 1e4 + 2e3 * t + 5e3 * (2.0 * std::f64::consts::PI * t / 3.0).sin();
        csv.push_str(&format!("{t},{},{r}\n", -r));
    }
    std::fs::write(d.join("ice_load.csv"), csv).unwrap();
    let (code, out, err) = icepd(&["period", "ice_load.csv", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let p = v["period_s"].as_f64().expect("a period");
    assert!((p - 3.0).abs() < 0.1, "period {p}");
    let (code, _, err) = icepd(&["period", "ice_load.csv", "--column", "fz_n"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("fz_n") && err.contains("resistance_n"),
        "{err}"
    );
}

#[test]
fn compare_sets_runs_side_by_side_over_their_common_window() {
    let d = scratch("compare");
    // Run a: 10 s, first contact at 1 s, resistance 20 kN, vertical 40 kN, with a summary;
    // run b: interrupted at 6 s (no summary), first contact at 2 s, 1.5 × the loads.
    let history = |end: f64, contact: f64, scale: f64| {
        let mut csv = String::from("t_s,fx_n,fy_n,fz_n,resistance_n\n");
        for i in 0..=(end * 10.0).round() as usize {
            let t = i as f64 / 10.0;
            let (r, z) = if t >= contact - 1e-9 {
                (2e4 * scale, 4e4 * scale)
            } else {
                (0.0, 0.0)
            };
            csv.push_str(&format!("{t},{},0,{z},{r}\n", -r));
        }
        csv
    };
    let (a, b) = (d.join("a"), d.join("b"));
    for dir in [&a, &b] {
        std::fs::create_dir_all(dir).unwrap();
    }
    std::fs::write(a.join("ice_load.csv"), history(10.0, 1.0, 1.0)).unwrap();
    std::fs::write(b.join("ice_load.csv"), history(6.0, 2.0, 1.5)).unwrap();
    std::fs::write(
        a.join("summary.json"),
        r#"{"mean_resistance_n": 20000.0, "fragments": 1234567,
            "energy": {"structure_work_j": 1000.0, "fracture_j": 125.0}}"#,
    )
    .unwrap();
    let (code, out, err) = icepd(&["compare", "a", "b"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("B: b (no summary.json: not finished)"),
        "{out}"
    );
    // The window is [2, 6] s, the latest first contact to the earliest end.
    assert!(
        out.contains("| [2.00, 6.00] s: mean resistance (kN) | 20 | 30 (+50.0%) |"),
        "{out}"
    );
    assert!(
        out.contains("| [2.00, 6.00] s: mean \\|F\\| (kN) | 44.72 | 67.08 (+50.0%) |"),
        "{out}"
    );
    assert!(out.contains("| fragments | 1,234,567 | — |"), "{out}");
    assert!(out.contains("| work: fracture | 12.5% | — |"), "{out}");
    let (code, out, err) = icepd(&["compare", "a", "b", "--from-s", "1", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["window_s"], serde_json::json!([1.0, 6.0]));
    assert_eq!(v["finished"], serde_json::json!([true, false]));
    // b has no load before 2 s: of its 51 rows in [1, 6] s, 41 carry 30 kN.
    let mb = v["window"][1]["mean_resistance_n"].as_f64().unwrap();
    assert!((mb - 3e4 * 41.0 / 51.0).abs() < 1e-6, "{mb}");
    // Bad input: a folder without a history, a window past the shorter run, one folder.
    let (code, _, err) = icepd(&["compare", "a", "c"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("ice_load.csv: no such file"), "{err}");
    let (code, _, err) = icepd(&["compare", "a", "b", "--from-s", "7"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(
            "--from-s must be below --to-s and below the end of the shortest run (6.0000 s)"
        ),
        "{err}"
    );
    let (code, _, err) = icepd(&["compare", "a"], &d);
    assert_eq!(code, 2, "{err}");
    // A window edge that is not a time: compare and period say which flag, in the same words.
    for args in [
        ["compare", "a", "b", "--to-s", "nan"],
        ["period", "a/ice_load.csv", "--to-s", "nan", "--json"],
    ] {
        let (code, _, err) = icepd(&args, &d);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains("--to-s = NaN is out of range; allowed: a finite time (s)"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn peaks_lists_the_impacts_of_a_load_history_and_checks_the_separation() {
    let d = scratch("peaks");
    // 10 s every 0.01 s: a 2 kN background with a 50 kN half-sine impact of 0.4 s every 2 s,
    // the first at 1 s; the row at 0.5 s is the first non-zero one (first contact).
    let mut csv = String::from("t_s,fx_n,resistance_n\n");
    for i in 0..1000 {
        let t = 0.01 * i as f64;
        let phase = (t - 1.0).rem_euclid(2.0);
        let impact = if t >= 1.0 && phase < 0.4 {
            5e4 * (std::f64::consts::PI * phase / 0.4).sin()
        } else {
            0.0
        };
        let r = if t >= 0.5 { 2e3 + impact } else { 0.0 };
        csv.push_str(&format!("{t},{},{r}\n", -r));
    }
    std::fs::write(d.join("ice_load.csv"), csv).unwrap();
    let (code, out, err) = icepd(&["peaks", "ice_load.csv", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert_eq!(v["count"].as_u64(), Some(5), "{v}");
    let interval = v["mean_interval_s"].as_f64().unwrap();
    assert!((interval - 2.0).abs() < 0.02, "{v}");
    let first = &v["peaks"][0];
    assert!((first["t_s"].as_f64().unwrap() - 1.2).abs() < 0.011, "{v}");
    assert!(
        (first["value_n"].as_f64().unwrap() - 5.2e4).abs() < 10.0,
        "{v}"
    );
    // Above a threshold higher than every impact there are none.
    let (code, out, _) = icepd(
        &["peaks", "ice_load.csv", "--threshold-n", "6e4", "--json"],
        &d,
    );
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert_eq!(v["count"].as_u64(), Some(0), "{v}");
    // Over an hour: five equal excesses of 32 kN over a 20 kN threshold in the 9.49 s from
    // first contact, so α = 32 kN and the Gumbel mode is 20 kN + α ln(5 · 3600 / 9.49).
    let (code, out, err) = icepd(
        &[
            "peaks",
            "ice_load.csv",
            "--threshold-n",
            "2e4",
            "--exposure-s",
            "3600",
            "--json",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let e = &v["extreme"];
    let alpha = e["alpha_n"].as_f64().unwrap();
    assert!((alpha - 3.2e4).abs() < 10.0, "{e}");
    let mode = 2e4 + alpha * (5.0f64 * 3600.0 / 9.49).ln();
    assert!(
        (e["most_probable_n"].as_f64().unwrap() - mode).abs() < 1.0,
        "{e}"
    );
    assert!(e["excess_cv"].as_f64().unwrap() < 0.01, "{e}");
    let (code, _, err) = icepd(&["peaks", "ice_load.csv", "--exposure-s", "1"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--exposure-s 1") && err.contains("interval"),
        "{err}"
    );
    let (code, _, err) = icepd(&["peaks", "ice_load.csv", "--separation", "1.5"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--separation 1.5") && err.contains("(0, 1]"),
        "{err}"
    );
}

#[test]
fn spectrum_puts_a_history_s_variance_at_its_frequencies_and_keeps_earlier_files() {
    let d = scratch("spectrum");
    // 40 s every 5 ms: a 5 kN sine at 0.5 Hz and a 1 kN one at 20 Hz on a 20 kN mean.
    let mut csv = String::from("t_s,fx_n,resistance_n\n");
    let tau = 2.0 * std::f64::consts::PI;
    for i in 0..8000 {
        let t = 0.005 * i as f64;
        let r = 2e4 + 5e3 * (tau * 0.5 * t).sin() + 1e3 * (tau * 20.0 * t).sin();
        csv.push_str(&format!("{t},{},{r}\n", -r));
    }
    std::fs::write(d.join("ice_load.csv"), csv).unwrap();
    let args = ["spectrum", "ice_load.csv", "--segment-s", "8", "--json"];
    let (code, out, err) = icepd(&args, &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let m = &v["spectrum"]["moments"];
    // Variance A²/2 of each sine: 12.5·10⁶ + 0.5·10⁶ N².
    let m0 = m["m0"].as_f64().unwrap();
    assert!((m0 - 13e6).abs() < 0.02 * 13e6, "{m}");
    assert!(
        (m["peak_frequency_hz"].as_f64().unwrap() - 0.5).abs() < 0.13,
        "{m}"
    );
    // Below 5 Hz only the slow sine: its variance and its 2 s period.
    let (code, out, err) = icepd(&[&args[..], &["--max-hz", "5"]].concat(), &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let m = &v["spectrum"]["moments"];
    assert!(
        (m["m0"].as_f64().unwrap() - 12.5e6).abs() < 0.02 * 12.5e6,
        "{m}"
    );
    assert!(
        (m["mean_crossing_period_s"].as_f64().unwrap() - 2.0).abs() < 0.05,
        "{m}"
    );
    // The CSV and the picture are written, and never overwritten.
    let write = [
        "spectrum",
        "ice_load.csv",
        "--csv",
        "psd.csv",
        "--png",
        "psd.png",
    ];
    let (code, _, err) = icepd(&write, &d);
    assert_eq!(code, 0, "{err}");
    let table = std::fs::read_to_string(d.join("psd.csv")).unwrap();
    assert!(table.starts_with("f_hz,psd\n") && table.lines().count() > 100);
    assert!(std::fs::metadata(d.join("psd.png")).unwrap().len() > 1000);
    let (code, _, err) = icepd(&write, &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--csv psd.csv") && err.contains("exists"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(d.join("psd.csv")).unwrap(), table);
    for (flag, value, range) in [
        ("--segment-s", "100", "8 samples"),
        ("--segment-s", "0", "positive"),
        ("--max-hz", "0.01", "resolution"),
    ] {
        let (code, _, err) = icepd(&["spectrum", "ice_load.csv", flag, value], &d);
        assert_eq!(code, 2, "{flag} {value}: {err}");
        for s in [flag, value, range] {
            assert!(err.contains(s), "{flag} {value}: '{s}' not in {err}");
        }
    }
}

#[test]
fn plot_redraws_a_load_history_and_names_a_missing_file() {
    let d = scratch("plot");
    let mut csv = String::from("t_s,fx_n,fy_n,fz_n,resistance_n\n");
    for i in 0..500 {
        let t = 0.01 * i as f64;
        let r = 1e4 * (1.0 + (3.0 * t).sin());
        csv.push_str(&format!("{t},{},{},{},{r}\n", -r, 0.1 * r, 2.0 * r));
    }
    std::fs::write(d.join("ice_load.csv"), &csv).unwrap();
    let (code, out, err) = icepd(&["plot", "."], &d);
    assert_eq!(code, 0, "{err}");
    let png = d.join("plots").join("ice_load.png");
    assert_eq!(out.trim(), "./plots/ice_load.png");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // A history with the load's moment gets its plot too; rows where it is unknown (NaN, a
    // run resumed from an older checkpoint) are left out of it.
    let with_moment: String = csv
        .lines()
        .enumerate()
        .map(|(k, l)| match k {
            0 => format!("{l},mx_nm,my_nm,mz_nm\n"),
            1..=100 => format!("{l},NaN,NaN,NaN\n"),
            _ => format!("{l},{k},{},-{k}\n", 2 * k),
        })
        .collect();
    std::fs::write(d.join("ice_load.csv"), with_moment).unwrap();
    let (code, out, err) = icepd(&["plot", "."], &d);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.lines().collect::<Vec<_>>(),
        ["./plots/ice_load.png", "./plots/ice_moment.png"]
    );
    let bytes = std::fs::read(d.join("plots").join("ice_moment.png")).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::write(d.join("ice_load.csv"), &csv).unwrap();
    // With the hull panels of a run, their pressure–area plot too; a foreign header is named.
    std::fs::write(
        d.join("hull_panels.csv"),
        "t_s,p_0.5m_pa,f_0.5m_n,area_0.5m_m2,p_1m_pa,f_1m_n,area_1m_m2\n\
         0.1,2e6,5e5,0.25,6e5,6e5,1\n0.2,1e6,2.5e5,0.25,7e5,7e5,1\n",
    )
    .unwrap();
    let (code, out, err) = icepd(&["plot", "."], &d);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.lines().collect::<Vec<_>>(),
        ["./plots/ice_load.png", "./plots/panel_pressure.png"]
    );
    let bytes = std::fs::read(d.join("plots").join("panel_pressure.png")).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::write(d.join("hull_panels.csv"), "t_s,p_half_pa\n0.1,2e6\n").unwrap();
    let (code, _, err) = icepd(&["plot", "."], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("hull_panels.csv") && err.contains("t_s,p_half_pa"),
        "{err}"
    );
    std::fs::remove_file(d.join("hull_panels.csv")).unwrap();
    let (code, _, err) = icepd(&["plot", "no-such-run"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no-such-run/ice_load.csv"), "{err}");
    std::fs::write(d.join("ice_load.csv"), "t_s,fx_n\n0,1\n").unwrap();
    let (code, _, err) = icepd(&["plot", "."], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("fy_n"), "{err}");
    // A bad row before the last (session 25's audit: it was skipped without a word).
    std::fs::write(
        d.join("ice_load.csv"),
        "t_s,fx_n,fy_n,fz_n\n0,1,0,2\n0.1,x,0,2\n0.2,1,0,2\n",
    )
    .unwrap();
    let (code, _, err) = icepd(&["plot", "."], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("line 3: no number in column fx_n"), "{err}");
}

#[test]
fn croasdale_json_and_a_bad_slope() {
    let d = scratch("croasdale");
    let (code, out, err) = icepd(&["croasdale", "--width", "2", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    // 0.68 σ_f (ρ_w g h⁵/E)^¼ × 2 m for the paper's 0.5 m ice: 2 × 15.68 kN.
    let vz = v["vertical_n"].as_f64().unwrap();
    assert!((vz / 31_366.0 - 1.0).abs() < 1e-3, "V = {vz}");
    let h = v["horizontal_n"].as_f64().unwrap();
    assert!((h / vz - 20f64.to_radians().tan()).abs() < 1e-9);
    let (code, _, err) = icepd(&["croasdale", "--slope-deg", "95"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--slope-deg = 95") && err.contains("< 90"),
        "{err}"
    );
}

#[test]
fn croasdale_cone_json_ride_up_and_bad_flags() {
    let d = scratch("croasdale-cone");
    let cone = [
        "croasdale",
        "--cone-diameter",
        "4",
        "--slope-deg",
        "45",
        "--friction",
        "0.15",
        "--json",
    ];
    let (code, out, err) = icepd(&cone, &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    // By hand (`empirical::cone`): ξ = 1.15/0.85, L_c = 6.747 m, l_c = 4 + π² L_c/4 = 20.648 m,
    // H_B = 15.68 kN/m · ξ · l_c = 438.1 kN, F_H = H_B / (1 − H_B/(σ_f h l_c)) = 455.3 kN.
    let hb = v["breaking_n"].as_f64().unwrap();
    assert!((hb / 438_116.0 - 1.0).abs() < 1e-4, "H_B = {hb}");
    let fh = v["horizontal_n"].as_f64().unwrap();
    assert!((fh / 455_291.0 - 1.0).abs() < 1e-4, "F_H = {fh}");
    // 1 m of ride-up adds w z h ρ_i g ξ / sin α before the in-plane factor.
    let (code, out, err) = icepd(&[&cone[..], &["--ride-up-height", "1"]].concat(), &d);
    assert_eq!(code, 0, "{err}");
    let r: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let ride = 4.0 * 0.5 * 920.0 * 9.81 * (1.15 / 0.85) / 45f64.to_radians().sin();
    let hr = r["ride_up_n"].as_f64().unwrap();
    assert!((hr / ride - 1.0).abs() < 1e-9, "H_R = {hr}, by hand {ride}");
    // The 2-D flags do not mix with the cone, the cone's flags need it, bad values name the flag.
    let (code, _, err) = icepd(&["croasdale", "--cone-diameter", "4", "--width", "2"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot be used with"), "{err}");
    let (code, _, err) = icepd(&["croasdale", "--downward"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--cone-diameter"), "{err}");
    let (code, _, err) = icepd(&["croasdale", "--cone-diameter", "0"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--cone-diameter = 0"), "{err}");
    let (code, _, err) = icepd(
        &[
            "croasdale",
            "--cone-diameter",
            "4",
            "--ride-up-height",
            "-1",
        ],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--ride-up-height = -1"), "{err}");
}

#[test]
fn riska_json_speed_units_and_a_bad_midbody() {
    let d = scratch("riska");
    let (code, out, err) = icepd(&["riska", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    // The paper's icebreaker in 0.5 m ice at 3 kn, hand calculation in `empirical::riska`.
    let r = v["r_n"].as_f64().unwrap();
    assert!((r - 295_552.0).abs() < 3.0, "R = {r}");
    // 3 kn given in m/s is the same ship.
    let (code, out, err) = icepd(&["riska", "--json", "--speed-ms", "1.5433333333333334"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    assert!((v["r_n"].as_f64().unwrap() - r).abs() < 1e-6);
    // The midbody defaults to half the ship length given.
    let r_of = |args: &[&str]| {
        let (code, out, err) = icepd(args, &d);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
        v["r_n"].as_f64().unwrap()
    };
    assert_eq!(
        r_of(&["riska", "--json", "--length", "150"]),
        r_of(&[
            "riska",
            "--json",
            "--length",
            "150",
            "--parallel-length",
            "75"
        ])
    );
    // A midbody longer than the ship leaves no room for the bow.
    let (code, _, err) = icepd(&["riska", "--parallel-length", "90"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--parallel-length = 90") && err.contains("≤ length_m"),
        "{err}"
    );
}

#[test]
fn iso19906_json_and_a_bad_coefficient() {
    let d = scratch("iso19906");
    let (code, out, err) = icepd(&["iso19906", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    // 2.8 MPa · 0.5^−0.4 · 4^−0.16 · 0.5 m · 2 m (hand calculation in `empirical::iso19906`).
    let f = v["load_n"].as_f64().unwrap();
    assert!((f - 2.9597e6).abs() < 200.0, "F = {f}");
    let (code, _, err) = icepd(&["iso19906", "--cr", "-1"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--cr = -1") && err.contains("[1e4, 1e9] Pa"),
        "{err}"
    );
    // MPa typed as Pa.
    let (code, _, err) = icepd(&["iso19906", "--cr", "2.8"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--cr = 2.8") && err.contains("not MPa"),
        "{err}"
    );
}

#[test]
fn run_and_check_take_settings_and_name_a_bad_key() {
    let d = scratch("set");
    let (code, out, err) = icepd(&["check", "--set", "ice.layers=2", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    // The demo's 0.75 m sheet with 2 particles through it instead of 3.
    assert_eq!(v["lattice"][2].as_u64(), Some(2), "{v}");
    assert_eq!(v["dx_m"].as_f64(), Some(0.375));
    // The line the lattice puts in the load's spectrum: the structure passing a column, v/dx.
    let speed = v["speed_m_per_s"].as_f64().unwrap();
    let line = v["lattice_line_hz"].as_f64().unwrap();
    assert!((line - speed / 0.375).abs() < 1e-12, "{v}");
    // The contact line says which contact physics is on.
    let (code, out, err) = icepd(&["check", "--set", "contact.ice_friction=0.2"], &d);
    assert_eq!(code, 0, "{err}");
    let contact = out.lines().find(|l| l.starts_with("contact:")).expect(&out);
    assert!(
        contact.contains("hull friction none")
            && contact.contains("ice–ice contact on, friction μ = 0.2"),
        "{contact}"
    );
    let (code, _, err) = icepd(&["check", "--set", "contact.ice_friction=1.5"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("contact.ice_friction = 1.5"), "{err}");
    let (code, _, err) = icepd(&["run", "--set", "water.bouyancy=hydrostatic"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("water.bouyancy"), "{err}");
    assert!(
        !d.join("runs").exists(),
        "nothing written for a refused run"
    );
}

/// Session 25's audit: `specimen` wrote its summary.json into an unfinished run's folder (and
/// resuming the run then replaced it); `run`, `sweep` and `convergence` wrote into each
/// other's folders. Now no command writes into another's results, `--overwrite` or not.
#[test]
fn no_command_writes_into_another_commands_results() {
    let d = scratch("kinds");
    std::fs::create_dir_all(d.join("scenarios")).unwrap();
    std::fs::write(d.join("scenarios/base.toml"), icepd_cli::cmd_run::DEMO_TOML).unwrap();
    std::fs::write(
        d.join("sw.toml"),
        "base = \"scenarios/base.toml\"\n[vary]\nice.thickness_m = [0.5, 0.75]\n",
    )
    .unwrap();
    let folder = |name: &str, files: &[&str]| {
        let o = d.join(name);
        std::fs::create_dir_all(&o).unwrap();
        for f in files {
            std::fs::write(o.join(f), "x").unwrap();
        }
        name.to_string()
    };
    let specimen = ["specimen", "--load", "tension", "--dx", "0.0175"];
    let cases: Vec<(String, Vec<&str>, &str)> = vec![
        (
            folder("unfinished-run", &["run.json", "checkpoint.bin"]),
            [&specimen[..], &["--overwrite"]].concat(),
            "`icepd run`",
        ),
        (
            folder("sweep", &["sweep.toml"]),
            vec!["run", "--overwrite"],
            "`icepd sweep`",
        ),
        (
            folder("specimen", &["summary.json", "force_displacement.csv"]),
            vec!["convergence", "--load", "tension", "--dx", "0.0175"],
            "`icepd specimen`",
        ),
        (
            folder("convergence", &["convergence.csv"]),
            vec!["sweep", "sw.toml", "--check"],
            "`icepd convergence`",
        ),
        (
            folder("run", &["summary.json", "ice_load.csv"]),
            vec!["sweep", "sw.toml"],
            "`icepd run`",
        ),
    ];
    for (o, args, holder) in cases {
        let args = [&args[..], &["--out", &o]].concat();
        let (code, _, err) = icepd(&args, &d);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(
            err.contains(holder) && err.contains("choose another --out"),
            "{args:?}: {err}"
        );
        for e in std::fs::read_dir(d.join(&o)).unwrap() {
            let e = e.unwrap();
            assert_eq!(
                std::fs::read_to_string(e.path()).unwrap(),
                "x",
                "{args:?} wrote {:?}",
                e.file_name()
            );
        }
    }
    // --tables-only on the folder of another sweep (none of its cases there) rewrites nothing.
    let o = folder("other-sweep", &["sweep.toml", "sweep.md"]);
    std::fs::create_dir_all(d.join(&o).join("cases/a")).unwrap();
    let (code, _, err) = icepd(&["sweep", "sw.toml", "--tables-only", "--out", &o], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("none of the 2 cases") && err.contains("holds: a"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(d.join(&o).join("sweep.md")).unwrap(),
        "x"
    );
}

/// Session 25's audit: `run --overwrite` left the earlier run's damage images and VTU frames
/// next to the new results. They are removed; files icepd does not write are kept.
#[test]
fn overwrite_removes_the_earlier_runs_snapshots() {
    let d = scratch("ow-snapshots");
    std::fs::write(d.join("s.toml"), coarse(0.02, "")).unwrap();
    let o = d.join("o");
    for (sub, f) in [
        ("", "run.json"),
        ("images", "damage_top_t0009.000.png"),
        ("images", "notes.txt"),
        ("vtk", "ice_000009.vtu"),
        ("plots", "ice_load.png"),
        ("plots", "mount.png"),
    ] {
        std::fs::create_dir_all(o.join(sub)).unwrap();
        std::fs::write(o.join(sub).join(f), "old").unwrap();
    }
    let (code, _, err) = icepd(
        &[
            "run",
            "s.toml",
            "--out",
            "o",
            "--overwrite",
            "--threads",
            "1",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(!o.join("images/damage_top_t0009.000.png").exists());
    assert!(!o.join("vtk/ice_000009.vtu").exists());
    // A rigid structure has no mount: the earlier run's mount plot goes, not left beside.
    assert!(!o.join("plots/mount.png").exists());
    assert_eq!(
        std::fs::read_to_string(o.join("images/notes.txt")).unwrap(),
        "old"
    );
    assert_ne!(
        std::fs::read(o.join("plots/ice_load.png")).unwrap(),
        b"old",
        "the plot is the new run's"
    );
    assert!(o.join("summary.json").is_file());
}

/// Session 25's audit: inputs that cannot make a run, or are a unit slip, are refused before
/// anything is written, with the key, the value and the range.
#[test]
fn unit_slips_and_runs_that_cannot_run_are_refused() {
    let d = scratch("slips");
    for (set, needles) in [
        (
            "ice.youngs_modulus_pa=1.8",
            &["ice.youngs_modulus_pa = 1.8", "not GPa"][..],
        ),
        (
            "run.duration_s=1e-6",
            &["run.duration_s = 0.000001", "shorter than one time step"],
        ),
        (
            "water.damping_per_s=1e7",
            &["water.damping_per_s = 10000000", "must be < 1"],
        ),
        (
            "ice.fixed_edges=[\"x+\",\"x+\"]",
            &["ice.fixed_edges", "twice"],
        ),
    ] {
        let (code, _, err) = icepd(&["run", "--set", set, "--out", "o"], &d);
        assert_eq!(code, 2, "{set}: {err}");
        for n in needles {
            assert!(err.contains(n), "{set}: '{n}' not in {err}");
        }
        assert!(!d.join("o").exists(), "{set}: nothing may be written");
    }
    for (args, needles) in [
        (
            &["lindqvist", "--youngs-modulus", "1.8"][..],
            &["--youngs-modulus", "not GPa"][..],
        ),
        (&["riska", "--thickness", "1e300"], &["1e300", "(0, 50] m"]),
        (
            &["croasdale", "--flexural-strength", "1.125"],
            &["--flexural-strength = 1.125", "not MPa"],
        ),
        (
            &["specimen", "--load", "tension", "--velocity", "100"],
            &["--velocity = 100", "[0.001, 1]"],
        ),
        (
            &["specimen", "--load", "tension", "--tensile-strength", "1"],
            &["--tensile-strength = 1", "not MPa"],
        ),
        // Too fine to hold in memory (857 M particles): refused before anything is allocated.
        (
            &["specimen", "--load", "tension", "--dx", "0.0001"],
            &["--dx = 0.0001", "at most 20,000,000"],
        ),
        (
            &["convergence", "--load", "tension", "--dx", "0.0001"],
            &["--dx = 0.0001", "at most 20,000,000"],
        ),
    ] {
        let (code, _, err) = icepd(args, &d);
        assert_eq!(code, 2, "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: '{n}' not in {err}");
        }
    }
    assert!(!d.join("runs").exists(), "nothing written");
}

/// Session 25's audit: `period` and `peaks` read NaN values and times that run backwards or
/// stand still, and printed a period from them.
#[test]
fn a_load_history_with_nan_or_times_that_do_not_increase_is_refused() {
    let d = scratch("history-bad");
    let history = |f: &dyn Fn(usize) -> (String, String)| {
        let mut csv = String::from("t_s,resistance_n\n");
        for i in 0..100 {
            let (t, r) = f(i);
            csv.push_str(&format!("{t},{r}\n"));
        }
        csv
    };
    for (name, csv, needles) in [
        (
            "nan.csv",
            history(&|i| {
                let r = if i == 50 {
                    "NaN".into()
                } else {
                    format!("{}", 1e4 + i as f64)
                };
                (format!("{}", 0.01 * i as f64), r)
            }),
            &["nan.csv line 52", "no finite number", "resistance_n"][..],
        ),
        (
            "backwards.csv",
            history(&|i| (format!("{}", 1.0 - 0.01 * i as f64), "1e4".into())),
            &["backwards.csv line 3", "not after the previous"],
        ),
        (
            "constant.csv",
            history(&|_| ("2.5".into(), "1e4".into())),
            &["constant.csv line 3", "times must increase"],
        ),
    ] {
        std::fs::write(d.join(name), csv).unwrap();
        for cmd in ["period", "peaks"] {
            let (code, _, err) = icepd(&[cmd, name], &d);
            assert_eq!(code, 2, "{cmd} {name}: {err}");
            for n in needles {
                assert!(err.contains(n), "{cmd} {name}: '{n}' not in {err}");
            }
        }
    }
}

#[test]
fn verify_griffith_refuses_bad_sizes_naming_the_flag() {
    let d = scratch("griffith");
    let (code, _, err) = icepd(&["verify", "griffith", "--a-over-horizon", "0.5"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--a-over-horizon = 0.5") && err.contains("[1, 50]"),
        "{err}"
    );
    let (code, _, err) = icepd(&["verify", "griffith", "--layers", "-1"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--layers -1") && err.contains("[1, 64]"),
        "{err}"
    );
    // A plate in plane stress is one layer (the default with --plane-stress).
    let (code, _, err) = icepd(
        &["verify", "griffith", "--plane-stress", "--layers", "3"],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--layers = 3") && err.contains("allowed 1"),
        "{err}"
    );
    let (code, _, err) = icepd(
        &[
            "verify",
            "griffith",
            "--a-over-horizon",
            "40",
            "--width-over-crack",
            "20",
        ],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--a-over-horizon, --width-over-crack, --height-over-width, --layers:")
            && err.contains("20,000,000"),
        "{err}"
    );
}

/// `icepd verify griffith` on a small, fast plate (a = 3δ, 3 layers, 10 transits) writing into
/// `out`, with `extra` flags.
fn small_griffith_plate(
    d: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> (i32, String, String) {
    let mut args = vec![
        "verify",
        "griffith",
        "--a-over-horizon",
        "3",
        "--layers",
        "3",
        "--height-over-width",
        "1.5",
        "--ramp-transits",
        "10",
        "--threads",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    icepd(&args, d)
}

#[test]
fn verify_griffith_out_writes_the_history_the_record_and_both_plots() {
    let d = scratch("griffith-out");
    let out = d.join("plate");
    let (code, stdout, err) = small_griffith_plate(&d, &out, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("of the Rayleigh speed"), "{stdout}");
    let history = std::fs::read_to_string(out.join("griffith.csv")).unwrap();
    assert!(
        history.starts_with("t_s,strain,stress_pa,new_broken_bonds,crack_half_length_m\n"),
        "{history}"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("griffith.json")).unwrap()).unwrap();
    let tip = record["crack_tip"].as_array().expect("crack_tip");
    let a = record["crack_half_length_m"].as_f64().unwrap();
    // The tip only moves outward, from beyond a.
    let xs: Vec<f64> = tip.iter().map(|p| p[1].as_f64().unwrap()).collect();
    assert!(xs.len() > 3 && xs[0] > a, "{xs:?}");
    assert!(xs.windows(2).all(|w| w[1] > w[0]), "{xs:?}");
    for png in ["griffith.png", "griffith_crack.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{png}");
    }
}

/// Regression: `verify griffith --out` created its folder without the shared guard, so it
/// replaced an earlier plate's results silently and wrote into other commands' folders.
#[test]
fn verify_griffith_never_overwrites_results_without_the_flag() {
    let d = scratch("griffith-guard");
    let out = d.join("plate");
    let plate = |extra: &[&str]| small_griffith_plate(&d, &out, extra);
    let (code, _, err) = plate(&[]);
    assert_eq!(code, 0, "{err}");
    let record = out.join("griffith.json");
    std::fs::write(&record, "earlier").unwrap();
    let (code, _, err) = plate(&[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("griffith.json") && err.contains("--overwrite"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&record).unwrap(), "earlier");
    let (code, _, err) = plate(&["--overwrite"]);
    assert_eq!(code, 0, "{err}");
    assert_ne!(std::fs::read_to_string(&record).unwrap(), "earlier");
    // Another command's folder is refused, --overwrite or not.
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "{}").unwrap();
    let (code, _, err) = plate(&["--overwrite"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("icepd run"), "{err}");
    assert!(!record.exists());
}

/// Regression: the log carried ANSI colour codes when stderr was not a terminal, so logs
/// redirected to files (the committed `*.txt` and `run-log.txt`) were full of escapes.
#[test]
fn a_log_not_written_to_a_terminal_has_no_colour_codes() {
    let d = scratch("plain-log");
    let (code, _, err) = icepd(
        &[
            "verify",
            "kalthoff-winkler",
            "--dx",
            "0.002",
            "--duration",
            "2e-6",
            "--threads",
            "1",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("INFO"), "{err}");
    assert!(!err.contains('\x1b'), "{err:?}");
}

/// `icepd verify kalthoff-winkler`: bad input names the flag and writes nothing; a coarse
/// plate writes its history, record and damage map, and is not overwritten without the flag.
#[test]
fn verify_kalthoff_winkler_refuses_bad_input_and_writes_its_results() {
    let d = scratch("kalthoff");
    let out = d.join("kw");
    let o = out.to_str().unwrap();
    let (code, _, err) = icepd(
        &[
            "verify",
            "kalthoff-winkler",
            "--edge-speed",
            "-3",
            "--out",
            o,
        ],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--edge-speed = -3") && err.contains("[0, 1000]"),
        "{err}"
    );
    assert!(!out.exists());
    // Two horizons and a spacing: 7.03 mm on the default 1 mm lattice.
    let (code, _, err) = icepd(&["verify", "kalthoff-winkler", "--fit-radius", "0.005"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--fit-radius = 0.005") && err.contains("two horizons"),
        "{err}"
    );
    // A plate one layer thick has no layers to calibrate in bending.
    let (code, _, err) = icepd(
        &[
            "verify",
            "kalthoff-winkler",
            "--plane-stress",
            "--surface-correction",
            "energy-bending",
            "--out",
            o,
        ],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--surface-correction = energy-bending") && err.contains("energy or off"),
        "{err}"
    );
    assert!(!out.exists());
    let plate = |extra: &[&str]| {
        let mut args = vec![
            "verify",
            "kalthoff-winkler",
            "--dx",
            "0.002",
            "--duration",
            "6e-5",
            "--threads",
            "1",
            "--out",
            o,
        ];
        args.extend_from_slice(extra);
        icepd(&args, &d)
    };
    let (code, stdout, err) = plate(&[]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("mean angle") && stdout.contains("experiment 70°"),
        "{stdout}"
    );
    let history = std::fs::read_to_string(out.join("kalthoff.csv")).unwrap();
    assert!(
        history.starts_with(
            "t_s,new_broken_bonds,left_length_m,left_angle_deg,right_length_m,right_angle_deg\n"
        ),
        "{history}"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("kalthoff.json")).unwrap()).unwrap();
    assert_eq!(record["lattice"][0].as_u64(), Some(100));
    assert!(
        record["left"]["length_m"].as_f64().unwrap() > 0.0,
        "{record}"
    );
    for name in ["kalthoff_damage.png", "kalthoff_crack.png"] {
        let png = std::fs::read(out.join(name)).unwrap();
        assert!(png.starts_with(b"\x89PNG"), "{name}");
    }
    // Both cracks' paths, from the tips outwards: left at x < 0, right at x > 0.
    let paths = std::fs::read_to_string(out.join("kalthoff_path.csv")).unwrap();
    assert!(paths.starts_with("crack,x_m,y_m\n"), "{paths}");
    let rows: Vec<Vec<f64>> = paths
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    for side in [-1.0, 1.0] {
        let xs: Vec<f64> = rows.iter().filter(|r| r[0] == side).map(|r| r[1]).collect();
        assert!(xs.len() >= 3, "{paths}");
        assert!(xs.iter().all(|&x| x * side > 0.0), "{paths}");
    }
    let (code, _, err) = plate(&[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("kalthoff.json") && err.contains("--overwrite"),
        "{err}"
    );
    // In plane stress: one layer, said so.
    let (code, stdout, err) = plate(&["--plane-stress", "--overwrite"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("100 × 50 × 1 particles (5000, plane stress"),
        "{stdout}"
    );
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("kalthoff.json")).unwrap()).unwrap();
    assert_eq!(record["config"]["plane_stress"].as_bool(), Some(true));
}

/// `icepd attainable`: the Lindqvist speed it finds is where `icepd lindqvist` gives the net
/// thrust (two code paths), a two-speed sweep gives the closed-form crossing of its line with
/// the thrust parabola, and bad input or an existing plot is refused.
#[test]
fn attainable_speed_is_where_thrust_meets_resistance() {
    let d = scratch("attainable");
    let sweep = d.join("sw");
    std::fs::create_dir_all(&sweep).unwrap();
    // 3 and 8 kn, 2.0e5 and 4.5e5 N, and a row of an unfinished case (NaN) that is skipped.
    std::fs::write(
        sweep.join("sweep.csv"),
        "structure.speed_kn,mean_resistance_n,case\n3,200000,speed_kn=3\n5,NaN,speed_kn=5\n8,450000,speed_kn=8\n",
    )
    .unwrap();
    let attainable = |t_b: &str, v_ow_kn: &str, extra: &[&str]| {
        let head = [
            "attainable",
            "--bollard-pull-n",
            t_b,
            "--open-water-speed-kn",
            v_ow_kn,
        ];
        icepd(&[&head[..], extra].concat(), &d)
    };
    let (t_b, v_ow_kn) = (6.0e5, 14.0);
    let (code, out, err) = attainable("6e5", "14", &["--sweep", "sw", "--json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    let knot = 1852.0 / 3600.0;
    let u = v_ow_kn * knot;
    let thrust = |v: f64| t_b * (1.0 - v / (3.0 * u) - 2.0 * v * v / (3.0 * u * u));

    // The sweep's line R = r0 + s (v − v0) meets the parabola at the larger root.
    let (v0, v1) = (3.0 * knot, 8.0 * knot);
    let s = (4.5e5 - 2.0e5) / (v1 - v0);
    let (a, b, c) = (
        2.0 * t_b / (3.0 * u * u),
        t_b / (3.0 * u) + s,
        2.0e5 - s * v0 - t_b,
    );
    let exact = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
    assert!(exact > v0 && exact < v1, "{exact}");
    assert_eq!(j["sweep"]["kind"], "speed", "{j}");
    let v = j["sweep"]["speed_ms"].as_f64().unwrap();
    assert!((v - exact).abs() < 1e-9 * exact, "{v} vs {exact}");

    // Lindqvist and Riska: `icepd lindqvist` / `icepd riska` at the speed found give the net
    // thrust there.
    for formula in ["lindqvist", "riska"] {
        assert_eq!(j[formula]["kind"], "speed", "{j}");
        let v = j[formula]["speed_ms"].as_f64().unwrap();
        let (code, out, err) = icepd(&[formula, "--speed-ms", &v.to_string(), "--json"], &d);
        assert_eq!(code, 0, "{err}");
        let r: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        let r = r["r_n"].as_f64().unwrap();
        assert!(
            (r - thrust(v)).abs() < 1e-6 * r,
            "{formula}: {r} vs {}",
            thrust(v)
        );
    }

    // Below the resistance at rest: stuck.
    let (code, out, _) = attainable("1e5", "14", &[]);
    assert_eq!(code, 0);
    assert!(out.contains("stuck"), "{out}");

    // Bad input: exit 2, named; an existing plot is not overwritten.
    let (code, _, err) = attainable("6e5", "-3", &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--open-water-speed-kn = -3 is out of range"),
        "{err}"
    );
    std::fs::write(d.join("p.png"), "earlier").unwrap();
    let (code, _, err) = attainable("6e5", "14", &["--plot", "p.png"]);
    assert_eq!(code, 2);
    assert!(err.contains("--plot p.png"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("p.png")).unwrap(), "earlier");
    let (code, _, err) = attainable("6e5", "14", &["--plot", "new.png"]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::metadata(d.join("new.png")).unwrap().len() > 1000);
}

/// The demo scenario with its `[structure.shape]` table's keys replaced by `shape`.
fn demo_with_shape(shape: &str) -> String {
    let demo = icepd_cli::cmd_run::DEMO_TOML;
    let start = demo
        .find("[structure.shape]")
        .expect("the demo has a shape");
    let end = demo[start..]
        .find("\n[")
        .map_or(demo.len(), |e| start + e + 1);
    format!(
        "{}[structure.shape]\n{shape}{}",
        &demo[..start],
        &demo[end..]
    )
}

#[test]
fn a_mesh_structure_is_found_from_its_scenario_s_folder_and_described_by_check() {
    let d = scratch("mesh");
    std::fs::create_dir_all(d.join("hulls")).unwrap();
    std::fs::create_dir_all(d.join("cases")).unwrap();
    // A 2 × 2 × 4 m box, its front face on the body origin, written in millimetres.
    let tris = icepd::bodies::mesh::box_triangles(
        glam::DVec3::new(-2000.0, -1000.0, -2000.0),
        glam::DVec3::new(0.0, 1000.0, 2000.0),
    );
    std::fs::write(
        d.join("hulls/box.stl"),
        icepd::bodies::mesh::write_binary_stl(&tris),
    )
    .unwrap();
    let text = demo_with_shape("kind = \"mesh\"\nfile = \"../hulls/box.stl\"\nscale = 0.001\n");
    std::fs::write(d.join("cases/box.toml"), &text).unwrap();
    // Run from the folder above: the path is the scenario's, not the working directory's.
    let (code, out, err) = icepd(&["check", "cases/box.toml", "--json"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let m = &v["mesh"];
    assert_eq!(m["triangles"].as_u64(), Some(12), "{v}");
    assert_eq!(m["vertices"].as_u64(), Some(8));
    assert!(
        (m["volume_m3"].as_f64().unwrap() - 16.0).abs() < 1e-9,
        "{m}"
    );
    assert!((m["area_m2"].as_f64().unwrap() - 40.0).abs() < 1e-9, "{m}");
    assert_eq!(m["waterline_entrance_m"].as_f64(), Some(2.0));
    assert!(
        std::path::Path::new(m["file"].as_str().unwrap()).is_absolute(),
        "{m}"
    );
    let (code, out, err) = icepd(&["check", "cases/box.toml"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("mesh: ") && out.contains("12 triangles"),
        "{out}"
    );
    // A sweep on that base finds it too.
    std::fs::write(
        d.join("sw.toml"),
        "base = \"cases/box.toml\"\n[vary]\nice.thickness_m = [0.5, 0.75]\n",
    )
    .unwrap();
    let sweep = icepd::sweep::Sweep::load(&d.join("sw.toml")).expect("sweep loads");
    for case in &sweep.cases {
        match &case.scenario.structure.shape {
            icepd::bodies::ShapeConfig::Mesh(c) => assert!(c.file.is_absolute()),
            other => panic!("{other:?}"),
        }
    }
    // Given with --set, the path is the working directory's, and the resolved scenario names
    // it absolute (so a resume from another folder finds it).
    std::fs::copy(d.join("hulls/box.stl"), d.join("hulls/box2.stl")).unwrap();
    let (code, out, err) = icepd(
        &[
            "check",
            "cases/box.toml",
            "--set",
            "structure.shape.file=hulls/box2.stl",
            "--json",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).expect("JSON");
    let file = std::path::PathBuf::from(v["mesh"]["file"].as_str().unwrap());
    assert!(file.is_absolute(), "{v}");
    assert!(file.ends_with("hulls/box2.stl") && file.exists(), "{v}");
    // In a sweep file's [set], the path is the sweep file's.
    std::fs::create_dir_all(d.join("sweeps")).unwrap();
    std::fs::write(
        d.join("sweeps/sw.toml"),
        "base = \"../cases/box.toml\"\n[set]\nstructure.shape.file = \"../hulls/box2.stl\"\n\
         [vary]\nice.thickness_m = [0.5, 0.75]\n",
    )
    .unwrap();
    let sweep = icepd::sweep::Sweep::load(&d.join("sweeps/sw.toml")).expect("sweep loads");
    for case in &sweep.cases {
        match &case.scenario.structure.shape {
            icepd::bodies::ShapeConfig::Mesh(c) => {
                assert!(c.file.is_absolute() && c.file.exists(), "{c:?}");
                assert!(c.file.ends_with("box2.stl"), "{c:?}");
            }
            other => panic!("{other:?}"),
        }
    }
    // A mesh with a hole: exit code 2, the key, the file and what is wrong.
    std::fs::write(
        d.join("hulls/box.stl"),
        icepd::bodies::mesh::write_binary_stl(&tris[1..]),
    )
    .unwrap();
    let (code, _, err) = icepd(&["check", "cases/box.toml"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("structure.shape.file")
            && err.contains("box.stl")
            && err.contains("not closed"),
        "{err}"
    );
}

#[test]
fn export_stl_writes_the_structure_as_a_closed_mesh_that_runs_back() {
    let d = scratch("export");
    let (code, out, err) = icepd(&["export-stl", "--out", "bow.stl"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("triangles") && out.contains("volume"), "{out}");
    let bytes = std::fs::read(d.join("bow.stl")).unwrap();
    let tris = icepd::bodies::mesh::read_stl(&bytes).unwrap();
    let mesh = icepd::bodies::mesh::TriMesh::new(&tris).expect("closed and oriented");
    assert!(!mesh.was_flipped());
    // The demo's bow model: 8 m from the stem to the aft cut, 10 m broad, keel 2.5 m down,
    // deck 1.5 m up, its raked stem 1.5·cot 20° = 4.121 m ahead at the deck.
    let (lo, hi) = mesh.bounding_box_m();
    let near = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-5);
    assert!(near(lo, [-8.0, -5.0, -2.5]), "{lo:?}");
    assert!(
        near(hi, [1.5 / 20f64.to_radians().tan(), 5.0, 1.5]),
        "{hi:?}"
    );
    // Not overwritten; a bad spacing is refused naming the flag.
    let (code, _, err) = icepd(&["export-stl", "--out", "bow.stl"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("exists"), "{err}");
    assert_eq!(std::fs::read(d.join("bow.stl")).unwrap(), bytes);
    let (code, _, err) = icepd(
        &["export-stl", "--out", "b2.stl", "--spacing-m", "-0.1"],
        &d,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--spacing-m") && err.contains("-0.1"), "{err}");
    assert!(!d.join("b2.stl").exists());
    // Run back as a mesh: `icepd check` reads it.
    let text = demo_with_shape("kind = \"mesh\"\nfile = \"bow.stl\"\nwaterline_entrance_m = 8.0\n");
    std::fs::write(d.join("mesh.toml"), text).unwrap();
    let (code, out, err) = icepd(&["check", "mesh.toml"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains(&format!("{} triangles", mesh.triangle_count())),
        "{out}"
    );
}

/// A compliant structure: `check` describes its mount, a bad mount is refused with the key,
/// the value and the range (exit 2, nothing written), and a run writes the mount's columns,
/// plot and summary.
#[test]
fn a_mount_is_described_by_check_refused_when_bad_and_recorded_by_run() {
    let d = scratch("mount");
    let mount =
        "[structure.mount]\nmass_kg = 2.0e4\nnatural_frequency_hz = 3.0\ndamping_ratio = 0.02\n";
    std::fs::write(d.join("s.toml"), coarse(0.2, mount)).unwrap();
    let (code, out, err) = icepd(&["check", "s.toml"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("mount: 2.0000e4 kg at 3 Hz, damping ratio 0.02 (k = 7.1061e6 N/m"),
        "{out}"
    );
    for (set, needle) in [
        (
            "structure.mount.mass_kg=-1",
            "structure.mount.mass_kg = -1: must be in (0, 1e12] kg",
        ),
        (
            "structure.mount.natural_frequency_hz=5000",
            "structure.mount.natural_frequency_hz = 5000: must be in (0, 1000] Hz",
        ),
        (
            "structure.mount.directions=[\"z\"]",
            "unknown variant `z`, expected `x` or `y`",
        ),
        (
            "structure.mount.directions=[\"y\", \"y\"]",
            "structure.mount.directions",
        ),
    ] {
        let (code, _, err) = icepd(&["run", "s.toml", "--out", "bad", "--set", set], &d);
        assert_eq!(code, 2, "{set}: {err}");
        assert!(err.contains(needle), "{set}: {err}");
        assert!(!d.join("bad").exists(), "{set}: nothing is written");
    }
    let (code, _, err) = icepd(&["run", "s.toml", "--out", "o", "--threads", "1"], &d);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(d.join("o/ice_load.csv")).unwrap();
    assert!(
        csv.starts_with("t_s,fx_n,fy_n,fz_n,resistance_n,structure_x_m,broken_bonds,mx_nm,my_nm,mz_nm,mount_x_m,mount_y_m,mount_vx_m_per_s,mount_vy_m_per_s\n"),
        "{}",
        csv.lines().next().unwrap()
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    assert_eq!(v["mount"]["natural_frequency_hz"], 3.0);
    assert!(
        v["mount"]["max_abs_x_m"].as_f64().unwrap() > 0.0,
        "{}",
        v["mount"]
    );
    assert!(d.join("o/plots/mount.png").is_file());
    // `icepd plot` redraws it from the history.
    std::fs::remove_file(d.join("o/plots/mount.png")).unwrap();
    let (code, out, err) = icepd(&["plot", "o"], &d);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("mount.png"), "{out}");
    assert!(d.join("o/plots/mount.png").is_file());
    // A rigid structure's files have neither.
    std::fs::write(d.join("r.toml"), coarse(0.05, "")).unwrap();
    let (code, _, err) = icepd(&["run", "r.toml", "--out", "r", "--threads", "1"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("r/summary.json")).unwrap()).unwrap();
    assert!(v.get("mount").is_none());
    assert!(!d.join("r/plots/mount.png").exists());
}

/// Broken ice: `check` says how many floes and cut bonds, bad values are refused with the key,
/// the value and the range and nothing is written, and a run records the field.
#[test]
fn a_floe_field_is_described_by_check_refused_when_bad_and_recorded_by_run() {
    let d = scratch("floes");
    std::fs::write(
        d.join("s.toml"),
        coarse(0.05, "[ice.floes]\nmean_size_m = 1.5\nseed = 2\n"),
    )
    .unwrap();
    let (code, out, err) = icepd(&["check", "s.toml"], &d);
    assert_eq!(code, 0, "{err}");
    let line = out
        .lines()
        .find(|l| l.starts_with("floes: "))
        .unwrap_or_else(|| panic!("no floes line: {out}"));
    assert!(line.contains("(mean size 1.5 m, seed 2)"), "{line}");
    for (set, needle) in [
        (
            "ice.floes.mean_size_m=0.1",
            "ice.floes.mean_size_m = 0.1: must be in [0.4000, 4.2426] m",
        ),
        (
            "ice.floes.seed=-1",
            "ice.floes.seed = -1: must be an integer in [0, ",
        ),
        ("ice.floes.size=2", "unknown field `size`"),
    ] {
        let (code, _, err) = icepd(&["run", "s.toml", "--out", "bad", "--set", set], &d);
        assert_eq!(code, 2, "{set}: {err}");
        assert!(err.contains(needle), "{set}: {err}");
        assert!(!d.join("bad").exists(), "{set}: nothing is written");
    }
    let (code, _, err) = icepd(&["run", "s.toml", "--out", "o", "--threads", "1"], &d);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    let (floes, cut) = (
        v["floes"]["floes"].as_u64().unwrap(),
        v["floes"]["bonds_cut"].as_u64().unwrap(),
    );
    assert!(line.contains(&format!("floes: {floes} ")), "{line}");
    assert!(line.contains(&format!("{cut} bonds cut")), "{line}");
    assert!(v["broken_bonds"].as_u64().unwrap() >= cut);
    let frag = std::fs::read_to_string(d.join("o/fragments.csv")).unwrap();
    let first: Vec<&str> = frag.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[1].parse::<u64>().unwrap(), floes, "{frag}");
}

/// `icepd bench`: a tiny plate times its steps and reports them as JSON; a ship bench from a
/// folder without a checkpoint is refused, naming the flag and the folder.
#[test]
fn bench_reports_json_and_refuses_a_folder_without_a_checkpoint() {
    let d = scratch("bench");
    let (code, out, err) = icepd(
        &[
            "bench",
            "--case",
            "plate",
            "--nx",
            "8",
            "--ny",
            "8",
            "--nz",
            "2",
            "--steps",
            "3",
            "--threads",
            "1",
            "--json",
        ],
        &d,
    );
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["particles"], 128);
    assert_eq!(j["steps"], 3);
    assert!(j["ms_per_step"].as_f64().unwrap() > 0.0, "{j}");
    // Every directed bond of the plate, each evaluated once a step.
    assert!(j["bonds"].as_u64().unwrap() > 128, "{j}");

    std::fs::create_dir_all(d.join("empty")).unwrap();
    let (code, _, err) = icepd(&["bench", "--case", "ship", "--from", "empty"], &d);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--from") && err.contains("empty") && err.contains("checkpoint"),
        "{err}"
    );
}
