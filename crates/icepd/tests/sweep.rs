//! Parameter sweeps on a tiny sheet (1,200 particles, 0.15 s simulated, about a second per
//! case): key-path overrides and their rejection, resuming after a kill, the tables and fits.
use icepd::sweep::{self, linear_fit, CaseState, Event, RunOptions, Sweep, SweepError};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

const BASE: &str = r#"
title = "tiny cylinder"
[ice]
length_m = 4.0
width_m = 4.0
thickness_m = 0.6
layers = 3
critical_stretch_compression = 0.003133
[structure]
speed_m_per_s = 2.0
start_gap_m = 0.0
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.6
height_m = 4.0
[run]
duration_s = 0.15
snapshot_interval_s = 0.0
vtk = false
images = false
"#;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("icepd-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("scenarios")).unwrap();
    std::fs::write(d.join("scenarios/base.toml"), BASE).unwrap();
    d
}

/// Writes `sweeps/<name>.toml` (base at ../scenarios/base.toml) and loads it.
fn sweep_file(dir: &Path, name: &str, body: &str) -> (PathBuf, Result<Sweep, String>) {
    std::fs::create_dir_all(dir.join("sweeps")).unwrap();
    let p = dir.join("sweeps").join(format!("{name}.toml"));
    std::fs::write(&p, format!("base = \"../scenarios/base.toml\"\n{body}")).unwrap();
    let s = Sweep::load(&p).map_err(|e| {
        assert!(e.is_input(), "bad input must be an input error: {e}");
        e.to_string()
    });
    (p, s)
}

fn quiet(_: Event<'_>) {}

const TWO_THICKNESSES: &str = r#"
fit = "ice.thickness_m"
[vary]
ice.thickness_m = [0.6, 0.8]
[reference]
label = "made-up"
mean_resistance_n = [1.0e5, 2.0e5]
"#;

#[test]
fn overrides_apply_by_key_path_in_layers() {
    let d = scratch("layers");
    let (_, s) = sweep_file(
        &d,
        "ok",
        r#"
unset = ["ice.critical_stretch_compression"]
[set]
ice.compressive_strength_pa = 5.3e6
"run.duration_s" = 0.1
[vary]
ice.youngs_modulus_pa = [1.8e9, 2.65e9]
structure.speed_m_per_s = [1, 2.5]
"#,
    );
    let s = s.unwrap();
    // Product of axes, first axis slowest; names from the last key segment.
    let names: Vec<&str> = s.cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "youngs_modulus_pa=1.8e9,speed_m_per_s=1",
            "youngs_modulus_pa=1.8e9,speed_m_per_s=2.5",
            "youngs_modulus_pa=2.65e9,speed_m_per_s=1",
            "youngs_modulus_pa=2.65e9,speed_m_per_s=2.5",
        ]
    );
    assert_eq!(
        s.varied,
        ["ice.youngs_modulus_pa", "structure.speed_m_per_s"]
    );
    let c = &s.cases[2];
    assert_eq!(c.scenario.ice.youngs_modulus_pa, 2.65e9);
    assert_eq!(c.scenario.structure.speed_m_per_s, Some(1.0)); // integer 1 read as a float
    assert_eq!(c.scenario.run.duration_s, 0.1); // quoted dotted key in [set]
    assert_eq!(c.scenario.ice.thickness_m, 0.6); // from the base
                                                 // Titled by the sweep (its file name here) and the case, not by the base.
    assert_eq!(
        c.scenario.title,
        "ok: youngs_modulus_pa=2.65e9,speed_m_per_s=1"
    );
    // Compressive strength held: s0c = σc / E; the tensile stretch keeps its default.
    assert_eq!(c.scenario.ice.s0_compression(), 5.3e6 / 2.65e9);
    assert_eq!(s.cases[0].scenario.ice.s0_compression(), 5.3e6 / 1.8e9);
    assert_eq!(c.scenario.ice.s0_tension(), 0.000625);
    // Resolved: the derived stretch is recorded next to the strength.
    assert_eq!(
        c.scenario.ice.critical_stretch_compression,
        Some(5.3e6 / 2.65e9)
    );
}

#[test]
fn unknown_key_paths_and_bad_values_are_rejected_naming_the_path() {
    let d = scratch("reject");
    let cases = [
        // (sweep body, what the message must name)
        (
            "[vary]\nice.thicknes_m = [0.5, 0.6]\n",
            vec!["ice.thicknes_m", "unknown key path", "thickness_m"],
        ),
        (
            "[set]\nrn.duration_s = 1\n[vary]\nice.thickness_m = [0.5]\n",
            vec!["rn.duration_s", "unknown key path"],
        ),
        (
            "[set]\nstructure.shape.radius = 1\n[vary]\nice.thickness_m = [0.5]\n",
            vec!["structure.shape.radius", "unknown key path", "radius_m"],
        ),
        (
            "[vary]\nice.thickness_m = [0.5, -1.0]\n",
            vec!["ice.thickness_m", "-1", "> 0"],
        ),
        (
            "[vary]\nice.layers = [4, 4.5]\n",
            vec!["ice.layers", "4.5"],
        ),
        (
            "[vary]\nice.thickness_m.x = [1]\n",
            vec!["ice.thickness_m", "not a table"],
        ),
        (
            // The base gives s0c; a strength disagreeing with it needs `unset`.
            "[vary]\nice.compressive_strength_pa = [5.3e6]\n",
            vec!["ice.critical_stretch_compression", "compressive_strength_pa", "unset"],
        ),
        (
            "unset = [\"ice.critical_stretch_compression\"]\n[vary]\nice.compressive_strength_pa = [5.3]\n",
            vec!["ice.compressive_strength_pa", "5.3", "Pa"],
        ),
        (
            "unset = [\"ice.no_such_key\"]\n[vary]\nice.thickness_m = [0.5]\n",
            vec!["unset", "ice.no_such_key"],
        ),
        (
            "[vary]\nice.thickness_m = []\n",
            vec!["ice.thickness_m", "non-empty list"],
        ),
        (
            "[set]\nice.thickness_m = 0.5\n[vary]\nice.thickness_m = [0.5]\n",
            vec!["ice.thickness_m", "both"],
        ),
        (
            "fit = \"ice.width_m\"\n[vary]\nice.thickness_m = [0.5, 0.6]\n",
            vec!["fit.x", "ice.width_m"],
        ),
        (
            "[vary]\nice.thickness_m = [0.5, 0.6]\n[reference]\nmean_resistance_n = [1.0]\n",
            vec!["reference.mean_resistance_n", "2 numbers"],
        ),
        (
            "[[case]]\nname = \"a/b\"\nset = { ice.thickness_m = 0.5 }\n",
            vec!["a/b", "name"],
        ),
        ("varry = 1\n", vec!["varry", "allowed"]),
        (
            "plot_x_log = 1\n[vary]\nice.thickness_m = [0.5]\n",
            vec!["plot_x_log", "true or false"],
        ),
        (
            "plot_x_log = true\n[vary]\nstructure.track_offset_m = [0.0, 0.1]\n",
            vec!["plot_x_log", "structure.track_offset_m = 0", "> 0"],
        ),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        let (p, s) = sweep_file(&d, &format!("bad{i}"), body);
        let e = s.expect_err(body);
        assert!(
            e.contains(&p.display().to_string()),
            "the message names the file: {e}"
        );
        for w in want {
            assert!(e.contains(w), "{body}\n→ {e}\nmissing {w:?}");
        }
    }
}

#[test]
fn a_logarithmic_plot_axis_is_read() {
    let d = scratch("plot-log");
    let (_, s) = sweep_file(
        &d,
        "log",
        "plot_x_log = true\n[vary]\nice.thickness_m = [0.05, 0.5]\n",
    );
    let s = s.expect("valid sweep");
    assert!(s.plot_x_log);
    assert_eq!(s.plot_x.as_deref(), Some("ice.thickness_m"));
    let (_, s) = sweep_file(&d, "lin", "[vary]\nice.thickness_m = [0.05, 0.5]\n");
    assert!(!s.expect("valid sweep").plot_x_log, "linear by default");
}

#[test]
fn explicit_cases_take_their_own_values_and_references() {
    let d = scratch("explicit");
    let (_, s) = sweep_file(
        &d,
        "cases",
        r#"
unset = ["ice.critical_stretch_compression"]
[set]
ice.youngs_modulus_pa = 1.8e9
[[case]]
name = "weak"
set = { ice.compressive_strength_pa = 4.0e6 }
reference = { mean_resistance_n = 2.3e5 }
[[case]]
name = "strong-stiff"
set = { ice.compressive_strength_pa = 6.0e6, ice.youngs_modulus_pa = 3.0e9 }
"#,
    );
    let s = s.unwrap();
    assert_eq!(
        s.varied,
        ["ice.compressive_strength_pa", "ice.youngs_modulus_pa"]
    );
    let (a, b) = (&s.cases[0], &s.cases[1]);
    assert_eq!(a.scenario.ice.s0_compression(), 4.0e6 / 1.8e9);
    // A case's own value wins over [set].
    assert_eq!(b.scenario.ice.youngs_modulus_pa, 3.0e9);
    assert_eq!(b.scenario.ice.s0_compression(), 6.0e6 / 3.0e9);
    // The column of a key the case does not set shows the value in force.
    assert_eq!(a.values[1], Some(toml::Value::Float(1.8e9)));
    assert_eq!(a.reference, [("mean_resistance_n".to_string(), 2.3e5)]);
    assert!(b.reference.is_empty());
    assert_eq!(s.reference_quantities, ["mean_resistance_n"]);
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn col(rows: &[Vec<String>], name: &str) -> usize {
    rows[0]
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", rows[0]))
}

#[test]
fn killed_sweep_reruns_only_the_missing_cases() {
    let d = scratch("resume");
    let (_, s) = sweep_file(&d, "thick", TWO_THICKNESSES);
    let s = s.unwrap();
    let out = d.join("out");
    let opts = RunOptions::default();
    let r = sweep::run(&s, &out, &opts, &quiet).unwrap();
    assert_eq!(r.ran, ["thickness_m=0.6", "thickness_m=0.8"]);
    assert!(r.skipped.is_empty() && r.missing.is_empty());
    let kept = out.join("cases/thickness_m=0.6/summary.json");
    let kept_text = std::fs::read_to_string(&kept).unwrap();
    let csv_before = std::fs::read_to_string(out.join("sweep.csv")).unwrap();

    // Kill during the second case: its summary.json (written last) is missing, and a file of
    // the interrupted run lies around.
    let killed = out.join("cases/thickness_m=0.8");
    std::fs::remove_file(killed.join("summary.json")).unwrap();
    std::fs::write(killed.join("stale.txt"), "from the killed run").unwrap();
    let r = sweep::run(&s, &out, &opts, &quiet).unwrap();
    assert_eq!(r.ran, ["thickness_m=0.8"]);
    assert_eq!(r.skipped, ["thickness_m=0.6"]);
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), kept_text);
    assert!(killed.join("summary.json").exists());
    assert!(
        !killed.join("stale.txt").exists(),
        "a half-written case is redone from scratch"
    );
    // Same physics as before (only the wall time differs): the run is deterministic.
    let strip_wall = |t: &str| -> Vec<Vec<String>> {
        let rows: Vec<Vec<String>> = t
            .lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect();
        let w = rows[0].iter().position(|h| h == "wall_s").unwrap();
        rows.into_iter()
            .map(|mut r| {
                r.remove(w);
                r
            })
            .collect()
    };
    let csv_after = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(strip_wall(&csv_after), strip_wall(&csv_before));

    // Nothing left to do.
    let r = sweep::run(&s, &out, &opts, &quiet).unwrap();
    assert!(r.ran.is_empty());
    assert_eq!(r.skipped.len(), 2);

    // A changed scenario on the same DIR is refused, and the results stay untouched.
    let (_, s2) = sweep_file(
        &d,
        "thick2",
        &TWO_THICKNESSES.replace("[vary]", "[set]\nrun.duration_s = 0.1\n[vary]"),
    );
    let e = sweep::run(&s2.unwrap(), &out, &opts, &quiet).unwrap_err();
    assert!(e.is_input(), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("different scenario") && msg.contains("run.duration_s: 0.15 → 0.1"),
        "{msg}"
    );
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), kept_text);

    // Asking for other frames, images or log lines only is the same run: kept, and said so.
    let held = &s.cases[0].scenario.run;
    let (_, s3) = sweep_file(
        &d,
        "thick3",
        &TWO_THICKNESSES.replace(
            "[vary]",
            &format!(
                "[set]\nrun.vtk = {}\nrun.log_every = {}\n[vary]",
                !held.vtk,
                held.log_every + 7
            ),
        ),
    );
    let said = std::sync::Mutex::new(Vec::new());
    let listen = |e: Event<'_>| {
        if let Event::Skipped {
            case,
            output_differs,
        } = e
        {
            said.lock()
                .unwrap()
                .push(format!("{case}: {}", output_differs.join("; ")));
        }
    };
    let r = sweep::run(&s3.unwrap(), &out, &opts, &listen).unwrap();
    assert!(r.ran.is_empty(), "{:?}", r.ran);
    assert_eq!(r.skipped.len(), 2);
    let expected = format!(
        "thickness_m=0.6: run.vtk: {} → {}; run.log_every: {} → {}",
        held.vtk,
        !held.vtk,
        held.log_every,
        held.log_every + 7
    );
    assert_eq!(said.lock().unwrap()[0], expected);
    assert_eq!(std::fs::read_to_string(&kept).unwrap(), kept_text);
}

#[test]
fn interrupted_sweep_resumes_from_the_checkpoint_as_if_never_stopped() {
    let d = scratch("interrupt");
    let body = TWO_THICKNESSES.replace("[vary]", "[set]\nrun.log_every = 100\n[vary]");
    let (_, s) = sweep_file(&d, "thick", &body);
    let s = s.unwrap();
    let whole = d.join("whole");
    sweep::run(&s, &whole, &RunOptions::default(), &quiet).unwrap();

    // Stop (as on SIGINT) during the second case, at step 600 of its 1,633.
    let out = d.join("out");
    let stop = AtomicBool::new(false);
    let opts = RunOptions {
        stop: Some(&stop),
        ..RunOptions::default()
    };
    let on = |e: Event<'_>| {
        if let Event::Progress { case, progress } = e {
            if case == "thickness_m=0.8" && progress.step >= 600 {
                stop.store(true, Ordering::SeqCst);
            }
        }
    };
    let e = sweep::run(&s, &out, &opts, &on).unwrap_err();
    let SweepError::Interrupted {
        interrupted,
        not_started,
    } = &e
    else {
        panic!("expected an interruption, got {e}");
    };
    assert_eq!(interrupted, &["thickness_m=0.8 (step 600)"]);
    assert!(not_started.is_empty(), "{not_started:?}");
    let case = &s.cases[1];
    let dir = Sweep::case_dir(&out, case);
    assert_eq!(
        sweep::case_state(&dir, case).unwrap(),
        CaseState::Resumable { step: 600 }
    );
    assert!(!dir.join("summary.json").exists());
    // The tables hold the finished case only.
    let rows = csv_rows(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 2, "{rows:?}");

    // A rerun continues the case from step 600 and writes what the uninterrupted sweep wrote.
    let resumed = std::sync::Mutex::new(Vec::new());
    let on = |e: Event<'_>| {
        if let Event::Resuming { case, step } = e {
            resumed.lock().unwrap().push((case.to_string(), step));
        }
    };
    let r = sweep::run(&s, &out, &RunOptions::default(), &on).unwrap();
    assert_eq!(r.ran, ["thickness_m=0.8"]);
    assert_eq!(r.skipped, ["thickness_m=0.6"]);
    assert_eq!(
        *resumed.lock().unwrap(),
        [("thickness_m=0.8".to_string(), 600)]
    );
    let read = |root: &Path, f: &str| {
        std::fs::read_to_string(Sweep::case_dir(root, case).join(f)).unwrap()
    };
    assert_eq!(read(&out, "ice_load.csv"), read(&whole, "ice_load.csv"));
    assert_eq!(read(&out, "fragments.csv"), read(&whole, "fragments.csv"));
    // run.json tells the two segments.
    let record: serde_json::Value = serde_json::from_str(&read(&out, "run.json")).unwrap();
    assert_eq!(record["segments"].as_array().unwrap().len(), 2, "{record}");
    assert!(!dir.join(icepd::sim::CHECKPOINT_FILE).exists());

    // A checkpoint of another scenario is not resumed: the case starts over.
    let other = d.join("other");
    std::fs::create_dir_all(Sweep::case_dir(&other, case)).unwrap();
    std::fs::copy(
        Sweep::case_dir(&whole, &s.cases[0]).join("scenario.resolved.toml"),
        Sweep::case_dir(&other, case).join("scenario.resolved.toml"),
    )
    .unwrap();
    std::fs::write(
        Sweep::case_dir(&other, case).join(icepd::sim::CHECKPOINT_FILE),
        b"not a checkpoint",
    )
    .unwrap();
    assert_eq!(
        sweep::case_state(&Sweep::case_dir(&other, case), case).unwrap(),
        CaseState::Partial
    );

    // A stop set before the sweep starts runs nothing and says so.
    let stop = AtomicBool::new(true);
    let e = sweep::run(
        &s,
        &d.join("none"),
        &RunOptions {
            stop: Some(&stop),
            ..RunOptions::default()
        },
        &quiet,
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("not started: thickness_m=0.6, thickness_m=0.8"),
        "{msg}"
    );
}

#[test]
fn results_of_another_physics_revision_are_not_taken_as_finished() {
    let d = scratch("stale");
    let (_, s) = sweep_file(&d, "thick", TWO_THICKNESSES);
    let s = s.unwrap();
    let out = d.join("out");
    sweep::run(&s, &out, &RunOptions::default(), &quiet).unwrap();
    let summary = Sweep::case_dir(&out, &s.cases[0]).join("summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    let line = format!("\"physics_revision\": {},", icepd::PHYSICS_REVISION);
    assert!(text.contains(&line), "{text}");
    // As written by code before the revision was recorded, and by a later revision.
    for (edited, says) in [
        (
            text.replace(&line, ""),
            "no recorded physics revision".to_string(),
        ),
        (
            text.replace(
                &line,
                &format!("\"physics_revision\": {},", icepd::PHYSICS_REVISION + 1),
            ),
            format!("physics revision {}", icepd::PHYSICS_REVISION + 1),
        ),
        // Revision 1, whose energy budgets are known to go wrong late in a ship run.
        (
            text.replace(&line, "\"physics_revision\": 1,"),
            "physics revision 1".to_string(),
        ),
    ] {
        std::fs::write(&summary, &edited).unwrap();
        let e = sweep::run(&s, &out, &RunOptions::default(), &quiet).unwrap_err();
        assert!(e.is_input(), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("thickness_m=0.6")
                && msg.contains(&says)
                && msg.contains("--accept-stale"),
            "{msg}"
        );
        assert_eq!(
            std::fs::read_to_string(&summary).unwrap(),
            edited,
            "never overwritten"
        );
        let opts = RunOptions {
            accept_stale: true,
            ..RunOptions::default()
        };
        let r = sweep::run(&s, &out, &opts, &quiet).unwrap();
        assert!(r.ran.is_empty());
        assert_eq!(r.skipped.len(), 2);
        let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
        assert!(md.contains(&format!("thickness_m=0.6 ({says}")), "{md}");
        // What is known to be wrong in a revision's results is said beside them.
        assert_eq!(
            md.contains("Revision 1 could let debris enter"),
            says == "physics revision 1",
            "{md}"
        );
    }
}

#[test]
fn case_filter_runs_part_and_jobs_do_not_change_results() {
    let d = scratch("filter");
    let (_, s) = sweep_file(&d, "thick", TWO_THICKNESSES);
    let s = s.unwrap();
    let out = d.join("out");
    let only = RunOptions {
        only: vec!["thickness_m=0.8".into()],
        ..RunOptions::default()
    };
    let r = sweep::run(&s, &out, &only, &quiet).unwrap();
    assert_eq!(r.ran, ["thickness_m=0.8"]);
    assert_eq!(r.missing, ["thickness_m=0.6"]);
    let rows = csv_rows(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 2, "header and the one finished case");
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(
        md.contains("Not finished") && md.contains("thickness_m=0.6"),
        "{md}"
    );
    // Tables only: nothing runs, the tables are written again from the finished case.
    std::fs::remove_file(out.join("sweep.csv")).unwrap();
    let tables = RunOptions {
        tables_only: true,
        ..RunOptions::default()
    };
    let r = sweep::run(&s, &out, &tables, &quiet).unwrap();
    assert!(r.ran.is_empty(), "{:?}", r.ran);
    assert_eq!(r.skipped, ["thickness_m=0.8"]);
    assert_eq!(r.missing, ["thickness_m=0.6"]);
    assert_eq!(csv_rows(&out.join("sweep.csv")), rows);
    assert!(!out.join("cases/thickness_m=0.6").exists());
    // On a folder with no sweep in it: an input error, and no folder made.
    let e = sweep::run(&s, &d.join("none"), &tables, &quiet).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("--tables-only"),
        "{e}"
    );
    assert!(!d.join("none").exists());
    // The rest, two at a time (one case left, so one job runs it).
    let jobs2 = RunOptions {
        jobs: 2.min(rayon::current_num_threads()),
        ..RunOptions::default()
    };
    let r = sweep::run(&s, &out, &jobs2, &quiet).unwrap();
    assert_eq!(r.ran, ["thickness_m=0.6"]);
    assert_eq!(r.skipped, ["thickness_m=0.8"]);

    // Both cases at once, each on its own pool, match the one-at-a-time results.
    let out2 = d.join("out2");
    sweep::run(&s, &out2, &jobs2, &quiet).unwrap();
    let a = csv_rows(&out.join("sweep.csv"));
    let b = csv_rows(&out2.join("sweep.csv"));
    let w = col(&a, "wall_s");
    for (ra, rb) in a.iter().zip(&b) {
        for (k, (x, y)) in ra.iter().zip(rb).enumerate() {
            if k != w {
                assert_eq!(x, y, "column {}", a[0][k]);
            }
        }
    }
    let e = sweep::run(
        &s,
        &out2,
        &RunOptions {
            jobs: rayon::current_num_threads() + 1,
            ..RunOptions::default()
        },
        &quiet,
    )
    .unwrap_err();
    assert!(e.is_input() && e.to_string().contains("--jobs"), "{e}");
    let e = sweep::run(
        &s,
        &out2,
        &RunOptions {
            only: vec!["nope".into()],
            ..RunOptions::default()
        },
        &quiet,
    )
    .unwrap_err();
    assert!(e.is_input() && e.to_string().contains("nope"), "{e}");
}

#[test]
fn tables_and_fits_hold_the_case_results() {
    let d = scratch("tables");
    let (_, s) = sweep_file(&d, "thick", TWO_THICKNESSES);
    let s = s.unwrap();
    let out = d.join("out");
    let r = sweep::run(&s, &out, &RunOptions::default(), &quiet).unwrap();
    let rows = csv_rows(&out.join("sweep.csv"));
    let head: Vec<&str> = rows[0].iter().map(String::as_str).collect();
    assert_eq!(
        head,
        [
            "ice.thickness_m",
            "mean_resistance_n",
            "mean_resistance_engaged_n",
            "max_resistance_n",
            "resistance_std_n",
            "resistance_std_engaged_n",
            "mean_vertical_n",
            "max_vertical_n",
            "min_vertical_n",
            "mean_load_magnitude_n",
            "mean_load_magnitude_engaged_n",
            "max_load_magnitude_n",
            "load_period_s",
            "resistance_peak_count",
            "resistance_peak_interval_s",
            "lindqvist_resistance_n",
            "riska_resistance_n",
            "wall_s",
            "reference_mean_resistance_n",
            "dx_m",
            "particles",
            "steps",
            "critical_stretch_tension",
            "critical_stretch_compression",
            "structure_work_j",
            "kinetic_share",
            "bonds_share",
            "fracture_share",
            "water_potential_share",
            "contact_share",
            "water_dissipation_share",
            "hull_dissipation_share",
            "fixed_edges_share",
            "ice_friction_share",
            "rest_share",
            "mean_moment_x_nm",
            "mean_moment_y_nm",
            "mean_moment_z_nm",
            "mean_moment_engaged_x_nm",
            "mean_moment_engaged_y_nm",
            "mean_moment_engaged_z_nm",
            "max_abs_moment_x_nm",
            "max_abs_moment_y_nm",
            "max_abs_moment_z_nm",
            "case",
        ]
    );
    assert_eq!(rows.len(), 3);
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (row, (h, refv)) in rows[1..].iter().zip([(0.6, 1.0e5), (0.8, 2.0e5)]) {
        let case = &row[col(&rows, "case")];
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("cases").join(case).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(row[0].parse::<f64>().unwrap(), h);
        // Every result column is the case's summary.json value, exactly.
        for q in [
            "mean_resistance_n",
            "max_resistance_n",
            "resistance_std_n",
            "mean_load_magnitude_n",
            "max_load_magnitude_n",
            "wall_s",
        ] {
            let v: f64 = row[col(&rows, q)].parse().unwrap();
            assert_eq!(v, summary[q].as_f64().unwrap(), "{q}");
        }
        // The load period: the summary's, recomputed from the case's history (the rows' median
        // spacing for the sample interval).
        let period = &row[col(&rows, "load_period_s")];
        match summary["load_period_s"].as_f64() {
            Some(p) => {
                let t: f64 = period.parse().unwrap();
                assert!((t - p).abs() <= 1e-6 * p, "{t} vs {p}");
            }
            None => assert!(period.parse::<f64>().map_or(true, f64::is_nan), "{period}"),
        }
        // The peaks: the summary's count and interval.
        let peaks = &summary["resistance_peaks"];
        assert_eq!(
            row[col(&rows, "resistance_peak_count")]
                .parse::<f64>()
                .unwrap(),
            peaks["count"].as_f64().unwrap()
        );
        assert!(peaks["count"].as_u64().unwrap() >= 1, "{peaks}");
        match peaks["mean_interval_s"].as_f64() {
            Some(i) => assert_eq!(
                row[col(&rows, "resistance_peak_interval_s")]
                    .parse::<f64>()
                    .unwrap(),
                i
            ),
            None => assert_eq!(peaks["count"].as_u64(), Some(1)),
        }
        // |F| is at least each component's share: its mean bounds the components' means.
        let q = |k: &str| summary[k].as_f64().unwrap();
        assert!(q("mean_load_magnitude_n") >= q("mean_resistance_n"));
        assert!(q("mean_load_magnitude_n") >= q("mean_vertical_n").abs());
        assert!(q("max_load_magnitude_n") >= q("mean_load_magnitude_n"));
        // The engaged mean where the run was long enough for one, NaN where not.
        let engaged = &row[col(&rows, "mean_resistance_engaged_n")];
        match summary["mean_resistance_engaged_n"].as_f64() {
            Some(e) => assert_eq!(engaged.parse::<f64>().unwrap(), e),
            None => assert!(
                engaged.parse::<f64>().map_or(true, f64::is_nan),
                "{engaged}"
            ),
        }
        // A cylinder is not a ship: no Lindqvist or Riska value, in the summary or the table.
        for q in ["lindqvist_resistance_n", "riska_resistance_n"] {
            assert!(summary[q].is_null(), "{q}: {}", summary[q]);
            let cell = &row[col(&rows, q)];
            assert!(cell.parse::<f64>().map_or(true, f64::is_nan), "{q}: {cell}");
        }
        assert_eq!(
            row[col(&rows, "reference_mean_resistance_n")]
                .parse::<f64>()
                .unwrap(),
            refv
        );
        assert_eq!(row[col(&rows, "dx_m")].parse::<f64>().unwrap(), h / 3.0);
        assert_eq!(row[col(&rows, "critical_stretch_compression")], "0.003133");
        // The energy shares: W is the summary's, each share its term over W, and with the rest
        // they add up to all of W.
        let e = &summary["energy"];
        let w = e["structure_work_j"].as_f64().unwrap();
        assert!(w > 0.0, "{e}");
        assert_eq!(
            row[col(&rows, "structure_work_j")].parse::<f64>().unwrap(),
            w
        );
        let share = |k: &str| row[col(&rows, k)].parse::<f64>().unwrap();
        assert_eq!(
            share("fracture_share"),
            e["fracture_j"].as_f64().unwrap() / w
        );
        let total: f64 = sweep::ENERGY_COLUMNS[1..].iter().map(|k| share(k)).sum();
        assert!((total - 1.0).abs() < 1e-9, "shares add up to {total}");
        assert!(
            share("hull_dissipation_share") > 0.0,
            "the rebound limit takes some"
        );
        // The moments: the summary's, axis by axis. A frictionless vertical cylinder's walls
        // push along horizontal radii, so it feels no moment about its axis at any step, while
        // the ice's push at the waterline pitches it.
        let moment = |k: &str, axis: usize| {
            let cell = &row[col(&rows, &format!("{k}_{}_nm", ["x", "y", "z"][axis]))];
            let v: f64 = cell.parse().unwrap();
            match summary[format!("{k}_nm")][axis].as_f64() {
                Some(m) => assert_eq!(v, m, "{k} {axis}"),
                None => assert!(v.is_nan(), "{k} {axis}: {cell}"),
            }
            v
        };
        for k in ["mean_moment", "mean_moment_engaged", "max_abs_moment"] {
            for axis in 0..3 {
                moment(k, axis);
            }
        }
        let pitch = moment("max_abs_moment", 1);
        assert!(pitch > 0.0, "{pitch}");
        assert!(moment("max_abs_moment", 2) < 1e-9 * pitch);
        let mean: f64 = row[col(&rows, "mean_resistance_n")].parse().unwrap();
        assert!(mean > 1e3, "the cylinder breaks ice: mean {mean} N");
        // The load varies about its mean: a finite, positive standard deviation.
        let sd: f64 = row[col(&rows, "resistance_std_n")].parse().unwrap();
        assert!(sd > 0.0 && sd.is_finite(), "resistance sd {sd} N");
        x.push(h);
        y.push(mean);
    }
    // The fit through two points: slope and intercept in closed form.
    let slope = (y[1] - y[0]) / (x[1] - x[0]);
    let intercept = y[0] - slope * x[0];
    let f = r.fits[0].fit.unwrap();
    assert!((f.slope / slope - 1.0).abs() < 1e-9, "{f:?} vs {slope}");
    assert!((f.intercept - intercept).abs() < 1e-9 * intercept.abs().max(slope));
    assert_eq!(f.n, 2);
    let fit_rows = csv_rows(&out.join("fit.csv"));
    assert_eq!(
        fit_rows[0][..7],
        ["y", "x", "x_power", "n", "slope", "intercept", "r2"]
    );
    assert_eq!(fit_rows[1][4].parse::<f64>().unwrap(), f.slope);
    assert_eq!(linear_fit(&x, &y).unwrap(), f);

    // spread.csv: the two cases' mean resistances, their mean and sample sd in closed form
    // (for two values sd = |a − b| / √2), the change from the first to the second.
    let sp = csv_rows(&out.join("spread.csv"));
    assert_eq!(
        sp[0],
        [
            "quantity",
            "n",
            "mean",
            "sd",
            "min",
            "max",
            "first",
            "last",
            "largest_change_from_first"
        ]
    );
    let m = sp
        .iter()
        .find(|r| r[0] == "mean_resistance_n")
        .expect("spread of the mean resistance");
    let v = |i: usize| m[i].parse::<f64>().unwrap();
    assert_eq!(m[1], "2");
    assert!((v(2) - 0.5 * (y[0] + y[1])).abs() < 1e-9 * y[0]);
    assert!((v(3) - (y[1] - y[0]).abs() / 2f64.sqrt()).abs() < 1e-9 * y[0]);
    assert_eq!((v(4), v(5)), (y[0].min(y[1]), y[0].max(y[1])));
    assert_eq!((v(6), v(7)), (y[0], y[1]));
    assert!((v(8) - (y[1] - y[0]) / y[0]).abs() < 1e-12);

    // The Markdown table: a row per case with the relative differences.
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    let mean0: f64 = rows[1][col(&rows, "mean_resistance_n")].parse().unwrap();
    let line = md
        .lines()
        .find(|l| l.starts_with("| 0.6 |"))
        .unwrap_or_else(|| panic!("no row for 0.6 in\n{md}"));
    // Mean, then Lindqvist and Riska with their differences (none for a cylinder), then the
    // made-up reference 1.0e5 N and the difference to it.
    let reference = 1.0e5;
    assert!(
        line.contains(&format!(
            "| {:.0} | — | — | — | — | {:.0} | {:+.1} % |",
            mean0,
            reference,
            100.0 * (mean0 - reference) / reference
        )),
        "{line}"
    );
    assert!(
        line.contains(&format!("| {:+.1} % |", 100.0 * (mean0 - 1.0e5) / 1.0e5)),
        "{line}"
    );
    assert!(md.contains("made-up: mean resistance (N)"), "{md}");
    assert!(md.contains("## Linear fits"), "{md}");
    // The energy table: W in kJ and the shares in percent.
    let energy = md
        .split("## Where the structure's work went")
        .nth(1)
        .unwrap_or_else(|| panic!("no energy table in\n{md}"));
    let line = energy.lines().find(|l| l.starts_with("| 0.6 |")).unwrap();
    let fracture: f64 = rows[1][col(&rows, "fracture_share")].parse().unwrap();
    assert!(
        line.contains(&format!("| {:.1} % |", 100.0 * fracture)),
        "{line}"
    );
    // The moment table: kN·m, the engaged mean where there is one.
    let moments = md
        .split("## Moment of the ice load")
        .nth(1)
        .unwrap_or_else(|| panic!("no moment table in\n{md}"));
    let line = moments.lines().find(|l| l.starts_with("| 0.6 |")).unwrap();
    let engaged: f64 = rows[1][col(&rows, "mean_moment_engaged_y_nm")]
        .parse()
        .unwrap();
    let whole: f64 = rows[1][col(&rows, "mean_moment_y_nm")].parse().unwrap();
    let my = if engaged.is_finite() { engaged } else { whole };
    assert!(
        line.contains(&format!("| {} |", sweep::md_num(my / 1e3))),
        "{line}"
    );
    let spread_line = md
        .lines()
        .find(|l| l.starts_with("| mean resistance (N) | 2 |"))
        .unwrap_or_else(|| panic!("no spread row in\n{md}"));
    assert!(
        spread_line.ends_with(&format!(
            "| {:+.1} % | {:+.1} % |",
            100.0 * (y[1] - y[0]) / y[0],
            100.0 * (y[1] - y[0]) / y[0]
        )),
        "{spread_line}"
    );
    for png in ["plots/mean_load.png", "plots/load_histories.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
        assert!(md.contains(png));
    }
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.toml")).unwrap(),
        std::fs::read_to_string(&s.file).unwrap()
    );

    // The same cases tabulated by a sweep file that asks for no fit: fit.csv goes, so the
    // folder never holds a fit its sweep.md does not show.
    assert!(out.join("fit.csv").exists());
    let (_, nofit) = sweep_file(
        &d,
        "nofit",
        &TWO_THICKNESSES.replace("fit = \"ice.thickness_m\"\n", ""),
    );
    let nofit = nofit.unwrap();
    assert!(nofit.fits.is_empty());
    let tables = RunOptions {
        tables_only: true,
        ..RunOptions::default()
    };
    sweep::run(&nofit, &out, &tables, &quiet).unwrap();
    assert!(!out.join("fit.csv").exists());
    assert!(!std::fs::read_to_string(out.join("sweep.md"))
        .unwrap()
        .contains("## Linear fits"));
    sweep::run(&s, &out, &tables, &quiet).unwrap();
    assert!(out.join("fit.csv").exists(), "back with the fit");
    // A folder of no case of this sweep is reported, left alone and not tabulated.
    std::fs::create_dir_all(out.join("cases/thickness_m=0.7")).unwrap();
    let foreign = std::sync::Mutex::new(Vec::new());
    let on = |e: Event<'_>| {
        if let Event::Foreign { folders } = e {
            foreign.lock().unwrap().extend_from_slice(folders);
        }
    };
    sweep::run(&s, &out, &tables, &on).unwrap();
    assert_eq!(*foreign.lock().unwrap(), ["thickness_m=0.7"]);
    assert!(out.join("cases/thickness_m=0.7").is_dir());
    assert_eq!(csv_rows(&out.join("sweep.csv")).len(), 3);
    std::fs::remove_dir(out.join("cases/thickness_m=0.7")).unwrap();

    // A summary written before |F| and the resistance's sd were recorded: the sweep computes
    // them from the case's ice_load.csv over the summary's windows, to the same values.
    let case = &rows[1][col(&rows, "case")];
    let path = out.join("cases").join(case).join("summary.json");
    let mut old: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    for k in [
        "mean_load_magnitude_n",
        "mean_load_magnitude_engaged_n",
        "max_load_magnitude_n",
        "resistance_peaks",
        "resistance_std_n",
        "resistance_std_engaged_n",
    ] {
        assert!(old.as_object_mut().unwrap().remove(k).is_some(), "{k}");
    }
    std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
    let r = sweep::run(&s, &out, &RunOptions::default(), &quiet).unwrap();
    assert!(r.ran.is_empty());
    let again = csv_rows(&out.join("sweep.csv"));
    for q in [
        "mean_load_magnitude_n",
        "mean_load_magnitude_engaged_n",
        "max_load_magnitude_n",
        "resistance_peak_count",
        "resistance_peak_interval_s",
        "resistance_std_n",
        "resistance_std_engaged_n",
    ] {
        let (a, b) = (&rows[1][col(&rows, q)], &again[1][col(&again, q)]);
        match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(a), Ok(b)) if a.is_finite() => {
                assert!((a - b).abs() <= 1e-9 * a.abs(), "{q}: {a} vs {b}")
            }
            _ => assert_eq!(a, b, "{q}"),
        }
    }
}

#[test]
fn strengths_give_critical_stretches() {
    use icepd::scenario::Scenario;
    let with = |extra: &str| {
        Scenario::from_toml(&BASE.replace(
            "critical_stretch_compression = 0.003133\n",
            &format!("youngs_modulus_pa = 2.0e9\n{extra}\n"),
        ))
    };
    // Neither given: the paper's stretches.
    let s = with("").unwrap();
    assert_eq!(
        (s.ice.s0_tension(), s.ice.s0_compression()),
        (0.000625, 0.003133)
    );
    // σ = E·s0 for each; the tensile stretch is not derived from the compressive strength.
    let s = with("compressive_strength_pa = 5.3e6").unwrap();
    assert_eq!(s.ice.s0_compression(), 5.3e6 / 2.0e9);
    assert_eq!(s.ice.s0_tension(), 0.000625);
    let s = with("compressive_strength_pa = 5.3e6\ntensile_strength_pa = 1.125e6").unwrap();
    assert_eq!(s.ice.s0_tension(), 1.125e6 / 2.0e9);
    // The resolved scenario carries both strength and stretch and reads back the same.
    let r = s.resolved();
    let back = Scenario::from_toml(&toml::to_string(&r).unwrap()).unwrap();
    assert_eq!(back.resolved(), r);
    // A stretch disagreeing with a strength, and strengths outside the range, are errors.
    let e =
        with("compressive_strength_pa = 5.3e6\ncritical_stretch_compression = 0.003").unwrap_err();
    assert_eq!(e.key, "ice.critical_stretch_compression", "{e}");
    assert!(e.allowed.contains("compressive_strength_pa"), "{e}");
    let e = with("tensile_strength_pa = 1.125").unwrap_err();
    assert_eq!(e.key, "ice.tensile_strength_pa", "{e}");
    let e = with("compressive_strength_pa = 5e8").unwrap_err();
    assert_eq!(
        e.key, "ice.critical_stretch_compression",
        "0.25 exceeds 0.1: {e}"
    );
}

/// A case folder whose scenario gave the tensile critical stretch is the finished case of a
/// sweep that gives the tensile strength resolving to the same stretch (and not of one that
/// resolves to another): the two readings of the paper's Case II share their 1.8 GPa case.
#[test]
fn a_strength_resolving_to_the_held_stretch_is_the_same_case() {
    let d = scratch("same-physics");
    let by_stretch =
        "[set]\nice.critical_stretch_tension = 0.000625\n[vary]\nice.youngs_modulus_pa = [1.8e9]\n";
    let by_strength =
        "[set]\nice.tensile_strength_pa = 1.125e6\n[vary]\nice.youngs_modulus_pa = [1.8e9]\n";
    let other = "[set]\nice.tensile_strength_pa = 1.2e6\n[vary]\nice.youngs_modulus_pa = [1.8e9]\n";
    let (_, a) = sweep_file(&d, "stretch", by_stretch);
    let (_, b) = sweep_file(&d, "strength", by_strength);
    let (_, c) = sweep_file(&d, "other", other);
    let (a, b, c) = (a.unwrap(), b.unwrap(), c.unwrap());
    let out = d.join("out");
    sweep::run(&a, &out, &RunOptions::default(), &quiet).unwrap();
    let dir = Sweep::case_dir(&out, &a.cases[0]);
    assert_eq!(Sweep::case_dir(&out, &b.cases[0]), dir, "same case name");
    assert_eq!(
        sweep::case_state(&dir, &b.cases[0]).unwrap(),
        CaseState::Finished
    );
    let e = sweep::case_state(&dir, &c.cases[0]).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("different scenario"),
        "{e}"
    );
    let r = sweep::run(&b, &out, &RunOptions::default(), &quiet).unwrap();
    assert!(r.ran.is_empty(), "nothing rerun");
}

/// `--set` (Sweep::load_with): a setting for every case on top of the file's [set], replacing
/// a key the file sets, refused for a key the sweep varies, and recorded in the table's header.
#[test]
fn command_line_settings_apply_to_every_case() {
    let d = scratch("cli-set");
    let (p, s) = sweep_file(&d, "two", TWO_THICKNESSES);
    s.unwrap();
    let extra = vec![
        sweep::parse_setting("ice.layers=2").unwrap(),
        sweep::parse_setting("run.duration_s=0.05").unwrap(),
    ];
    let s = Sweep::load_with(&p, &extra).unwrap();
    for c in &s.cases {
        assert_eq!(c.scenario.ice.layers, 2);
        assert_eq!(c.scenario.run.duration_s, 0.05);
    }
    assert_eq!(s.cases[1].scenario.ice.thickness_m, 0.8);
    let md = sweep::md_text(&s, &[], &[], &[], &[], &[]);
    assert!(md.contains("`ice.layers = 2`"), "{md}");
    let varied = vec![sweep::parse_setting("ice.thickness_m=1.0").unwrap()];
    let e = Sweep::load_with(&p, &varied).unwrap_err().to_string();
    // Named as the flag it came from, not as the file's [set].
    assert!(
        e.contains("--set ice.thickness_m") && e.contains("varies this key"),
        "{e}"
    );
    let bad = vec![sweep::parse_setting("ice.layerz=2").unwrap()];
    let e = Sweep::load_with(&p, &bad).unwrap_err().to_string();
    assert!(e.contains("layerz"), "{e}");
}

/// A sweep of a compliant structure tabulates its motion: `sweep.csv` gets the `mount_`
/// columns after the energy's and the moment's (a rigid sweep has none,
/// `tables_and_fits_hold_the_case_results`)
/// and `sweep.md` a section on the mount, from each case's `summary.json`.
#[test]
fn a_sweep_on_a_mount_tabulates_the_structure_s_motion() {
    let d = scratch("mount");
    let (_, s) = sweep_file(
        &d,
        "mount",
        r#"
[set]
structure.mount.mass_kg = 2.0e4
structure.mount.damping_ratio = 0.05
[vary]
structure.mount.natural_frequency_hz = [2.0, 8.0]
"#,
    );
    let s = s.unwrap();
    let out = d.join("out");
    let r = sweep::run(&s, &out, &RunOptions::default(), &quiet).unwrap();
    assert_eq!(r.results.len(), 2);
    let rows = csv_rows(&out.join("sweep.csv"));
    let (max_x, ratio, case) = (
        col(&rows, "mount_max_abs_x_m"),
        col(&rows, "mount_velocity_ratio"),
        col(&rows, "case"),
    );
    assert_eq!(
        col(&rows, "mount_mean_x_m"),
        col(&rows, "max_abs_moment_z_nm") + 1
    );
    assert_eq!(case, rows[0].len() - 1, "the case name stays last");
    let x: Vec<f64> = rows[1..]
        .iter()
        .map(|r| r[max_x].parse().unwrap())
        .collect();
    println!("largest offsets at 2 and 8 Hz: {x:?} m");
    assert!(x.iter().all(|v| *v > 0.0), "{x:?}");
    // Sixteen times the stiffness: the stiffer mount moves less.
    assert!(x[1] < x[0], "{x:?}");
    for (row, dir) in rows[1..]
        .iter()
        .zip(["natural_frequency_hz=2", "natural_frequency_hz=8"])
    {
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("cases").join(&row[case]).join("summary.json"))
                .unwrap(),
        )
        .unwrap();
        let want = summary["mount"]["velocity_ratio"].as_f64().unwrap();
        let got: f64 = row[ratio].parse().unwrap();
        assert!(
            (got / want - 1.0).abs() < 1e-9,
            "{dir}: {got} against {want}"
        );
    }
    let md = std::fs::read_to_string(out.join("sweep.md")).unwrap();
    assert!(md.contains("## The structure on its mount"), "{md}");
    // The bars of |ẋ| are escaped, so the table keeps its columns.
    assert!(md.contains("max \\|ẋ\\| / v"), "{md}");
    let section = &md[md.find("## The structure on its mount").unwrap()..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |i| i + 3)];
    let rows: Vec<&str> = section.lines().filter(|l| l.starts_with('|')).collect();
    let columns = |l: &str| l.replace("\\|", "").matches('|').count();
    assert!(rows.len() >= 4, "{section}");
    assert!(
        rows.iter().all(|l| columns(l) == columns(rows[0])),
        "{section}"
    );
}
