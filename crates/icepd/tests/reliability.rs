//! Checkpoint and resume, crash-safe output and blow-up detection on a coarse case: a
//! cylinder pushed into a small sheet (2700 particles) for a few hundred steps.
mod common;
use common::{run_until, tempdir, COARSE_SHEET};
use icepd::checkpoint::{self, CheckpointError};
use icepd::record::RunRecord;
use icepd::scenario::Scenario;
use icepd::sim::{self, RunOptions, RunOutcome, SimError, CHECKPOINT_FILE};
use std::path::Path;

/// 6 m × 6 m × 0.6 m, dx = 0.2 m; the cylinder touches the ice within the first steps and
/// breaks bonds, so contact, broken-bond contact pairs, snapshots and VTK frames all happen.
fn scenario(extra_run: &str) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
title = "reliability test"
{COARSE_SHEET}[structure]
speed_m_per_s = 6.0
start_gap_m = 0.0
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.8
height_m = 4.0
[run]
duration_s = 0.04
load_every = 7
log_every = 10
snapshot_interval_s = 0.01
snapshot_times_s = [0.0153]
images = false
{extra_run}
"#
    ))
    .unwrap()
}

/// The error of resuming `s` from the checkpoint in `dir`, which must be refused.
fn resume_refused(s: &Scenario, dir: &Path) -> SimError {
    let opts = RunOptions {
        resume: true,
        ..Default::default()
    };
    sim::run_with(s, dir, &opts, |_| {}).unwrap_err()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// summary.json without the wall-clock fields.
fn summary_physics(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_slice(&read(&dir.join("summary.json"))).unwrap();
    for k in ["wall_s", "ms_per_step", "timings"] {
        v.as_object_mut().unwrap().remove(k);
    }
    v
}

#[test]
fn interrupted_and_resumed_run_writes_identical_output() {
    let s = scenario("");
    let whole = tempdir("whole");
    let RunOutcome::Completed(summary) = run_until(&s, &whole, None, false) else {
        panic!("an uninterrupted run completes");
    };
    assert!(
        summary.broken_bonds > 100,
        "broken {}",
        summary.broken_bonds
    );
    assert!(summary.steps > 300, "steps {}", summary.steps);

    // Interrupted twice (the second time from a resumed run), then completed.
    let parts = tempdir("parts");
    let RunOutcome::Interrupted { step, .. } = run_until(&s, &parts, Some(120), false) else {
        panic!("the run stops on request");
    };
    assert_eq!(step, 120);
    assert!(parts.join(CHECKPOINT_FILE).is_file());
    assert!(!parts.join("summary.json").exists());
    // What a kill after the checkpoint leaves behind: rows past it and a torn last line. The
    // resume must cut them off.
    {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(parts.join("ice_load.csv"))
            .unwrap();
        f.write_all(b"9,9,9,9,9,9,9\n1.5,2").unwrap();
        // energy.csv is cut by the steps its rows carry: one past the checkpoint, then a torn one.
        let mut e = std::fs::OpenOptions::new()
            .append(true)
            .open(parts.join("energy.csv"))
            .unwrap();
        e.write_all(b"0.5,130,1,1,1,1,1,1,1,1,1,1,1,1,1,1\n0.6,1")
            .unwrap();
        // hull_panels.csv follows ice_load.csv's rows: a row past them, then a torn one.
        let mut h = std::fs::OpenOptions::new()
            .append(true)
            .open(parts.join("hull_panels.csv"))
            .unwrap();
        h.write_all(b"9,9,9,9\n1.5,2").unwrap();
    }
    let RunOutcome::Interrupted { step, .. } = run_until(&s, &parts, Some(250), true) else {
        panic!("the resumed run stops on request");
    };
    assert_eq!(step, 250);
    let RunOutcome::Completed(_) = run_until(&s, &parts, None, true) else {
        panic!("the twice-resumed run completes");
    };
    for f in [
        "ice_load.csv",
        "hull_panels.csv",
        "fragments.csv",
        "energy.csv",
        "vtk/ice.pvd",
        "vtk/structure.pvd",
        "vtk/ice_000002.vtu",
        "scenario.resolved.toml",
    ] {
        assert!(
            read(&whole.join(f)) == read(&parts.join(f)),
            "{f} differs between the uninterrupted and the resumed run"
        );
    }
    assert_eq!(summary_physics(&whole), summary_physics(&parts));
    assert!(
        !parts.join(CHECKPOINT_FILE).exists(),
        "a completed run drops its checkpoint"
    );
    let rec = RunRecord::read(&parts).expect("run.json");
    let statuses: Vec<&str> = rec.segments.iter().map(|s| s.status.as_str()).collect();
    assert_eq!(statuses, ["interrupted", "interrupted", "completed"]);
    assert_eq!(rec.segments[1].first_step, 120);
    assert_eq!(rec.segments[2].last_step, summary.steps);
    assert_eq!(rec.status, "completed");
    assert!(rec.wall_s > 0.0 && rec.end_utc.is_some());
    // Each segment names the bond kernel that ran (the kernels round differently).
    for seg in &rec.segments {
        assert_eq!(
            seg.bond_kernel.as_deref(),
            Some(icepd::bonds::Kernel::best().name())
        );
    }
}

/// With ice–ice friction (checkpoint format 9 carries its tally) an interrupted run resumes
/// to the same bits as an uninterrupted one, its friction energy included.
#[test]
fn a_run_with_ice_friction_resumes_to_the_same_bits() {
    let s = scenario("[contact]\nice_friction = 0.3");
    let whole = tempdir("friction-whole");
    let RunOutcome::Completed(full) = run_until(&s, &whole, None, false) else {
        panic!("completes");
    };
    let friction = full.energy.dissipated.map(|d| d.ice_friction_j);
    assert!(friction.is_some_and(|f| f > 0.0), "{:?}", full.energy);
    let parts = tempdir("friction-parts");
    run_until(&s, &parts, Some(120), false);
    let RunOutcome::Completed(resumed) = run_until(&s, &parts, None, true) else {
        panic!("the resumed run completes");
    };
    for f in ["ice_load.csv", "energy.csv", "fragments.csv"] {
        assert!(read(&whole.join(f)) == read(&parts.join(f)), "{f} differs");
    }
    assert_eq!(
        resumed
            .energy
            .dissipated
            .map(|d| d.ice_friction_j.to_bits()),
        friction.map(f64::to_bits)
    );
    assert_eq!(summary_physics(&whole), summary_physics(&parts));
}

/// A checkpoint is resumed by a scenario that names the tensile strength (σt = E·s0t) in place
/// of the critical stretch it resolves to: the same run (`Scenario::same_run_as`), with the same
/// output as the uninterrupted one; a strength resolving to another stretch is refused.
#[test]
fn a_checkpoint_resumes_under_a_strength_naming_its_stretch() {
    let s = scenario("");
    assert_eq!(s.ice.tensile_strength_pa, None);
    let whole = tempdir("named-whole");
    run_until(&s, &whole, None, false);
    let parts = tempdir("named-parts");
    run_until(&s, &parts, Some(120), false);

    let mut other = s.clone();
    other.ice.tensile_strength_pa = Some(1.2e6);
    let e = resume_refused(&other, &parts);
    assert!(
        matches!(&e, SimError::Checkpoint(CheckpointError::Mismatch(m)) if m.contains("ice.tensile_strength_pa")),
        "{e}"
    );

    let mut named = s.clone();
    named.ice.tensile_strength_pa = Some(1.125e6);
    assert_ne!(named.physics_hash(), s.physics_hash(), "named otherwise");
    assert!(named.same_run_as(&s));
    let RunOutcome::Completed(_) = run_until(&named, &parts, None, true) else {
        panic!("the run resumed under the strength completes");
    };
    let rec = RunRecord::read(&parts).expect("run.json");
    assert_eq!(rec.segments.len(), 2, "resumed, not started over");
    assert!(read(&whole.join("ice_load.csv")) == read(&parts.join("ice_load.csv")));
    assert!(read(&whole.join("fragments.csv")) == read(&parts.join("fragments.csv")));
}

#[test]
fn periodic_checkpoints_do_not_change_the_results() {
    let a = tempdir("plain");
    run_until(&scenario(""), &a, None, false);
    let b = tempdir("periodic");
    run_until(&scenario("checkpoint_every_steps = 25"), &b, None, false);
    assert!(read(&a.join("ice_load.csv")) == read(&b.join("ice_load.csv")));
    // By wall time: every 30 ms; the progress report shows that checkpoints were taken.
    let c = tempdir("timed");
    let s = scenario("checkpoint_every_min = 0.0005\ncheckpoint_every_steps = 0");
    let mut taken = std::collections::BTreeSet::new();
    let outcome = sim::run_with(&s, &c, &RunOptions::default(), |p| {
        taken.extend(p.checkpoint_step);
    })
    .unwrap();
    assert!(matches!(outcome, RunOutcome::Completed(_)));
    assert!(!taken.is_empty(), "no checkpoint by time");
    assert!(read(&a.join("ice_load.csv")) == read(&c.join("ice_load.csv")));
}

#[test]
fn resume_is_refused_for_a_changed_scenario_or_a_damaged_checkpoint() {
    let s = scenario("");
    let dir = tempdir("refuse");
    run_until(&s, &dir, Some(50), false);
    let ckpt = dir.join(CHECKPOINT_FILE);
    let good = read(&ckpt);

    // The checkpoint cadence may change on resume, the physics may not.
    let mut cadence = s.clone();
    cadence.run.checkpoint_every_steps = 10;
    assert_eq!(cadence.physics_hash(), s.physics_hash());
    let mut changed = s.clone();
    changed.run.duration_s = 0.05;
    assert_ne!(changed.physics_hash(), s.physics_hash());
    let e = resume_refused(&changed, &dir);
    assert!(
        matches!(&e, SimError::Checkpoint(CheckpointError::Mismatch(m)) if m.contains("run.duration_s")),
        "{e}"
    );

    // One flipped bit in the payload: the CRC refuses it before anything is applied.
    let mut bad = good.clone();
    let k = bad.len() / 2;
    bad[k] ^= 0x10;
    std::fs::write(&ckpt, &bad).unwrap();
    let e = resume_refused(&s, &dir);
    assert!(
        matches!(&e, SimError::Checkpoint(CheckpointError::Corrupt(_))),
        "{e}"
    );
    // Truncated.
    std::fs::write(&ckpt, &good[..good.len() - 100]).unwrap();
    assert!(matches!(
        checkpoint::load(&ckpt, |_, _| Ok(())),
        Err(CheckpointError::Corrupt(_))
    ));
    // Another format version.
    let mut other = good.clone();
    other[8..12].copy_from_slice(&99u32.to_le_bytes());
    std::fs::write(&ckpt, &other).unwrap();
    assert!(matches!(
        checkpoint::read_header(&ckpt),
        Err(CheckpointError::Version { found: 99 })
    ));
    // Not a checkpoint at all.
    std::fs::write(&ckpt, b"hello").unwrap();
    assert!(matches!(
        checkpoint::read_header(&ckpt),
        Err(CheckpointError::NotACheckpoint)
    ));
    // The good one still resumes.
    std::fs::write(&ckpt, &good).unwrap();
    assert!(matches!(
        run_until(&s, &dir, None, true),
        RunOutcome::Completed(_)
    ));
}

#[test]
fn blow_up_stops_with_a_diagnostic_and_keeps_the_last_good_checkpoint() {
    // Six times the stable step: the explicit scheme is unstable and the energy runs away.
    let base = scenario("");
    let stable = icepd::sim::Simulation::new(&base).unwrap().stable_dt;
    let s = scenario(&format!(
        "dt_s = {}\ncheckpoint_every_steps = 5",
        6.0 * stable
    ));
    let dir = tempdir("blowup");
    let e = sim::run_with(&s, &dir, &RunOptions::default(), |_| {}).unwrap_err();
    let SimError::BlowUp(b) = &e else {
        panic!("expected a blow-up, got {e}");
    };
    let icepd::sim::BlowUp {
        step,
        particle,
        quantity,
        cause,
        kept,
        ..
    } = &**b;
    let msg = e.to_string();
    assert!(*step > 0 && *step < 400, "{msg}");
    assert!(
        particle.contains("particle") || particle.contains("load"),
        "{msg}"
    );
    assert!(!quantity.is_empty(), "{msg}");
    assert!(
        cause.contains("stable limit") && cause.contains("6.00×"),
        "{msg}"
    );
    assert!(kept.contains("checkpoint (step"), "{msg}");
    // The kept checkpoint is readable and holds a finite state from before the blow-up.
    let (header, _, _) = checkpoint::read_identity(&dir.join(CHECKPOINT_FILE)).unwrap();
    assert_eq!(header.scenario_hash, s.physics_hash());
    let rec = RunRecord::read(&dir).unwrap();
    assert_eq!(rec.status, "blew up");
    assert!(rec.segments[0]
        .message
        .as_deref()
        .unwrap()
        .contains("blew up"));
    // Every CSV row written is complete and finite.
    let csv = String::from_utf8(read(&dir.join("ice_load.csv"))).unwrap();
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 10, "{line}");
        assert!(v.iter().all(|x| x.is_finite()), "{line}");
    }
}

#[test]
fn run_record_and_resolved_scenario_are_written() {
    let s = scenario("");
    let dir = tempdir("record");
    run_until(&s, &dir, None, false);
    let rec = RunRecord::read(&dir).expect("run.json");
    assert_eq!(rec.status, "completed");
    assert!(rec.version.starts_with("icepd "));
    assert_eq!(rec.threads, rayon::current_num_threads());
    assert!(rec.peak_memory_bytes > 0);
    assert!(rec.start_utc.ends_with('Z') && rec.start_utc.len() == 20);
    assert_eq!(rec.scenario_hash, format!("{:016x}", s.physics_hash()));
    // The resolved scenario has every default filled in and reads back as the same scenario.
    let text = String::from_utf8(read(&dir.join("scenario.resolved.toml"))).unwrap();
    assert!(text.contains("critical_stretch_tension") && text.contains("checkpoint_every_min"));
    let back = Scenario::from_toml(&text).unwrap();
    assert_eq!(back, s.resolved());
    assert_eq!(back.physics_hash(), s.physics_hash());
}

/// Checkpoints of the older formats resume: format 1 (no fracture tally), 2 (no dissipation
/// tallies), 3 (no fixed edges' tally), 4 (no added mass shed), 5 (no hull panels' maxima
/// since the last row) and 6–9 (no load moment) give the same loads, with what they did not
/// carry reported unknown (format 4's shed is 0: it had no added mass). The panel row of the
/// span resumed in holds only the steps after the resume, so it is at most the uninterrupted
/// run's. Their `ice_load.csv` had no moment columns: rewritten with them, unknown up to the
/// row of the span resumed in, and the uninterrupted run's after it.
#[test]
fn older_checkpoints_resume_with_what_they_lacked_unknown() {
    let s = scenario("");
    let whole = tempdir("v1-whole");
    let RunOutcome::Completed(full) = run_until(&s, &whole, None, false) else {
        panic!("completes");
    };
    assert!(
        full.energy.fracture_j.is_some_and(|f| f > 0.0)
            && full
                .energy
                .dissipated
                .is_some_and(|d| d.hull_rebound_j != 0.0),
        "{:?}",
        full.energy
    );
    // Format 10 appends the load's moment (per axis: an f64, then a series of one f64 per
    // row, after its u64 length) to format 9, which appends the ice–ice friction's tally
    // (one f64) to format 8, which adds only a
    // mount's state (none here) to format 7, which appends the most downward vertical load
    // (one f64) to format 6, which appends
    // the hull panels' maxima (a count, then 4 f64 per panel size) to format 5, which appends the added mass shed to format 4, which appends the fixed edges'
    // tally to format 3, which appends the five dissipation tallies to format 2, which appends
    // the fracture tally to format 1: each older payload is the current one without its tail.
    let header = String::from_utf8(read(&whole.join("hull_panels.csv"))).unwrap();
    let sides = header.lines().next().unwrap().matches("p_").count();
    assert!(sides >= 1, "{header}");
    let panels = 8 + 32 * sides;
    let panel_rows = |d: &Path| csv_rows(&d.join("hull_panels.csv")).1;
    for (version, tail) in [
        (1u32, 8 * 8),
        (2, 7 * 8),
        (3, 2 * 8),
        (4, 8),
        (5, 0),
        (6, 0),
        (8, 0),
        (9, 0),
    ] {
        let dir = tempdir(&format!("v{version}-parts"));
        run_until(&s, &dir, Some(120), false);
        let rows_at_checkpoint = csv_rows(&dir.join("ice_load.csv")).1.len();
        let moment = 3 * (8 + 8 + 8 * rows_at_checkpoint);
        // Format 9 appends the ice–ice friction's tally (one f64) to all before it.
        let tail = tail
            + if version < 6 { panels } else { 0 }
            + if version < 7 { 8 } else { 0 }
            + if version < 9 { 8 } else { 0 }
            + moment;
        let ckpt = dir.join(CHECKPOINT_FILE);
        let bytes = read(&ckpt);
        // Format 8 adds only a mount's state, which this rigid run has none of.
        assert_eq!(checkpoint::verify(&ckpt).unwrap().version, 10);
        // The panel section starts with its count of sizes.
        assert_eq!(
            bytes[bytes.len() - 16 - moment - panels..][..8],
            (sides as u64).to_le_bytes()
        );
        let head = 8 + 4 + 4 + 8 + 8 + 4;
        let payload = &bytes[head..bytes.len() - tail];
        let mut old = bytes[..head].to_vec();
        old[8..12].copy_from_slice(&version.to_le_bytes());
        old[24..32].copy_from_slice(&(payload.len() as u64).to_le_bytes());
        old[32..36].copy_from_slice(&crc32fast::hash(payload).to_le_bytes());
        old.extend_from_slice(payload);
        std::fs::write(&ckpt, &old).unwrap();
        assert_eq!(checkpoint::verify(&ckpt).unwrap().version, version);
        // ice_load.csv as those versions wrote it: without the moment columns.
        let load_csv = dir.join("ice_load.csv");
        let text = String::from_utf8(read(&load_csv)).unwrap();
        let old_csv: String = text
            .lines()
            .map(|l| l.split(',').take(7).collect::<Vec<_>>().join(",") + "\n")
            .collect();
        std::fs::write(&load_csv, old_csv).unwrap();
        let RunOutcome::Completed(resumed) = run_until(&s, &dir, None, true) else {
            panic!("the format-{version} checkpoint resumes");
        };
        let (whole_text, text) = (
            String::from_utf8(read(&whole.join("ice_load.csv"))).unwrap(),
            String::from_utf8(read(&load_csv)).unwrap(),
        );
        assert_eq!(whole_text.lines().count(), text.lines().count());
        for (k, (a, b)) in whole_text.lines().zip(text.lines()).enumerate() {
            let (a, b): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
            assert_eq!(a[..7], b[..7], "format {version}, line {k}");
            // Line 0 is the header; line n the n-th row. Rows up to and including the one
            // of the span resumed in (row 18: step 120 is in the span of steps 120–126) have
            // no moment, the rest have the uninterrupted run's.
            if k == 0 || k > rows_at_checkpoint + 1 {
                assert_eq!(a[7..], b[7..], "format {version}, line {k}");
            } else {
                assert!(
                    b[7..].iter().all(|c| *c == "NaN"),
                    "format {version}, line {k}: {b:?}"
                );
            }
        }
        // The summary's mean is unknown if its window holds a row without the moment.
        let last_unknown: f64 = text
            .lines()
            .nth(rows_at_checkpoint + 1)
            .unwrap()
            .split(',')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        if resumed.mean_window_s[0] <= last_unknown {
            assert!(resumed.mean_moment_nm.iter().all(|m| m.is_nan()));
        } else {
            assert_eq!(resumed.mean_moment_nm, full.mean_moment_nm);
        }
        assert_eq!(resumed.mean_resistance_n, full.mean_resistance_n);
        // Step 120 is 1 step into a span of 7 (`load_every`): only that span's row may differ.
        let (a, b) = (panel_rows(&whole), panel_rows(&dir));
        assert_eq!(a.len(), b.len());
        let mut differ = 0;
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x[0], y[0]);
            for k in 0..sides {
                assert!(y[1 + 3 * k] <= x[1 + 3 * k], "t = {}: {y:?} > {x:?}", x[0]);
            }
            differ += usize::from(x != y);
        }
        assert!(differ <= 1, "format {version}: {differ} panel rows differ");
        if version == 1 {
            assert_eq!(resumed.energy.fracture_j, None);
        } else {
            assert_eq!(resumed.energy.fracture_j, full.energy.fracture_j);
        }
        if version >= 4 {
            // Format 4 came before the added mass: nothing was shed, the rest is known.
            assert_eq!(resumed.energy.dissipated, full.energy.dissipated);
            assert_eq!(resumed.energy.remainder_j, full.energy.remainder_j);
        } else {
            assert_eq!(resumed.energy.dissipated, None);
            assert_eq!(resumed.energy.remainder_j, None);
        }
        // No format before 7 carried the most downward vertical load: unknown, not the
        // resumed span's.
        assert!(full.min_vertical_n <= 0.0, "{}", full.min_vertical_n);
        if version < 7 {
            assert!(
                resumed.min_vertical_n.is_nan(),
                "{}",
                resumed.min_vertical_n
            );
        } else {
            assert_eq!(resumed.min_vertical_n, full.min_vertical_n);
        }
        assert_eq!(resumed.max_vertical_n, full.max_vertical_n);
        assert_eq!(resumed.energy.kinetic_j, full.energy.kinetic_j);
        assert_eq!(
            resumed.energy.structure_contact_j,
            full.energy.structure_contact_j
        );
        assert_eq!(resumed.energy.ice_contact_j, full.energy.ice_contact_j);
        assert_eq!(
            resumed.energy.structure_work_j,
            full.energy.structure_work_j
        );
    }
}

/// The rows of a CSV as named cells.
fn csv_rows(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = String::from_utf8(read(p)).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (head, rows)
}

/// A run begun by a version whose `energy.csv` lacked a term (here the ice–ice contact
/// energy, added in session 23) resumes: the file is rewritten with today's columns, the rows
/// before the checkpoint keep their values with the missing term NaN, and the rows after are
/// those of an uninterrupted run.
#[test]
fn an_energy_csv_of_an_earlier_version_is_carried_on() {
    let s = scenario("");
    let whole = tempdir("csv-whole");
    let RunOutcome::Completed(full) = run_until(&s, &whole, None, false) else {
        panic!("completes");
    };
    assert!(full.energy.ice_contact_j > 0.0, "{:?}", full.energy);
    let dir = tempdir("csv-parts");
    let RunOutcome::Interrupted { step, .. } = run_until(&s, &dir, Some(120), false) else {
        panic!("stops on request");
    };
    // energy.csv as the earlier version wrote it: without the ice_contact_j column.
    let path = dir.join("energy.csv");
    let (head, rows) = csv_rows(&path);
    let drop = head.iter().position(|h| h == "ice_contact_j").unwrap();
    let keep = |v: &[String]| -> Vec<String> {
        v.iter()
            .enumerate()
            .filter(|(k, _)| *k != drop)
            .map(|(_, c)| c.clone())
            .collect()
    };
    let mut old = keep(&head).join(",") + "\n";
    let text = String::from_utf8(read(&path)).unwrap();
    for line in text.lines().skip(1) {
        let cells: Vec<String> = line.split(',').map(String::from).collect();
        old += &(keep(&cells).join(",") + "\n");
    }
    std::fs::write(&path, old).unwrap();
    let RunOutcome::Completed(_) = run_until(&s, &dir, None, true) else {
        panic!("the resumed run completes");
    };
    let (head2, got) = csv_rows(&path);
    let (head1, want) = csv_rows(&whole.join("energy.csv"));
    assert_eq!(head2, head1, "today's columns");
    assert_eq!(got.len(), want.len());
    let before = rows.iter().filter(|r| r[1] <= step as f64).count();
    assert!(
        before >= 2 && before < want.len(),
        "{before} rows before the checkpoint"
    );
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        for (c, (a, b)) in g.iter().zip(w).enumerate() {
            if c == drop && k < before {
                assert!(
                    a.is_nan(),
                    "row {k}: the term the old file lacked is unknown"
                );
            } else {
                assert_eq!(a.to_bits(), b.to_bits(), "row {k}, {}", head1[c]);
            }
        }
    }
    // A file that is not an energy budget at all is refused, not overwritten.
    let dir = tempdir("csv-alien");
    run_until(&s, &dir, Some(120), false);
    std::fs::write(dir.join("energy.csv"), "a,b\n1,2\n").unwrap();
    let e = resume_refused(&s, &dir);
    assert!(e.to_string().contains("energy.csv"), "{e}");
    assert_eq!(read(&dir.join("energy.csv")), b"a,b\n1,2\n");
}
