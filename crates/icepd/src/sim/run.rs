//! Running a scenario: the time loop, its summary, and the checks for a blow-up.

use super::*;

/// Summary of a run (`summary.json`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunSummary {
    pub title: String,
    /// [`crate::PHYSICS_REVISION`] of the code that computed the run.
    pub physics_revision: u32,
    /// Mean longitudinal resistance (N) over the icebreaking window.
    pub mean_resistance_n: f64,
    pub max_resistance_n: f64,
    /// Standard deviation of the resistance over `mean_window_s` (N), from the rows of
    /// `ice_load.csv` (each the mean over `run.load_every` steps): with the mean, what an ice
    /// tank reports of a resistance record.
    pub resistance_std_n: f64,
    /// The same over `engaged_window_s` (N).
    pub resistance_std_engaged_n: Option<f64>,
    pub mean_lateral_n: f64,
    pub mean_vertical_n: f64,
    /// Largest upward vertical load of a step (N); 0 if the load never points up.
    pub max_vertical_n: f64,
    /// Most downward vertical load of a step (N), e.g. an upward-breaking cone bending the ice
    /// up pushes the cone down; 0 if the load never points down, null (NaN) for a run resumed
    /// from a checkpoint written before it was recorded (format 6 or older).
    pub min_vertical_n: f64,
    /// Dominant period of the longitudinal load over the window (s); null (NaN) when none
    /// shorter than half the window dominates (`analysis::dominant_period`).
    pub load_period_s: f64,
    /// Peaks of the longitudinal load over the window, above its mean, by the Rayleigh
    /// separation (`analysis::peak_summary`).
    pub resistance_peaks: analysis::PeakSummary,
    /// Lindqvist's resistance for the `[ship]`, the ice and the speed (N); null unless the
    /// structure is a ship bow.
    pub lindqvist_resistance_n: Option<f64>,
    /// Riska's resistance for the same ship, ice thickness and speed (N); null unless the
    /// structure is a ship bow.
    pub riska_resistance_n: Option<f64>,
    /// The window [start, end] (s): from first contact (+ run.mean_window_start_s) to the end.
    pub mean_window_s: [f64; 2],
    pub mean_window: String,
    /// Mean resistance once the whole waterline breadth is in the ice (N): over
    /// `engaged_window_s`, continuous icebreaking as the empirical formulas assume. None when
    /// the run ends before (fewer than 10 load samples in the window).
    pub mean_resistance_engaged_n: Option<f64>,
    /// Mean vertical load over `engaged_window_s` (N).
    pub mean_vertical_engaged_n: Option<f64>,
    /// Mean magnitude |F| of the ice load vector of Eq. 11 (resistance, lateral and vertical
    /// together) over `mean_window_s` (N), from the rows of `ice_load.csv` (each the load
    /// averaged over `run.load_every` steps). The paper's "ice load" is that vector; which of
    /// its scalars its mean loads are is not said (docs/model.md, "Ice load").
    pub mean_load_magnitude_n: f64,
    /// The same over `engaged_window_s` (N).
    pub mean_load_magnitude_engaged_n: Option<f64>,
    /// Largest |F| of a row of `ice_load.csv` (N).
    pub max_load_magnitude_n: f64,
    /// Mean moment of the ice load about the structure's origin over `mean_window_s` (N·m;
    /// x roll, y pitch, z yaw, world axes; `ice_load.csv` `mx_nm,my_nm,mz_nm`): the origin
    /// is the shape's own (docs/bodies.md; a bow's is its stem on the waterline), and
    /// `analysis::moment_about` moves it elsewhere. Null where a row is unknown (a run
    /// resumed from a checkpoint of format 9 or older).
    pub mean_moment_nm: [f64; 3],
    /// The same over `engaged_window_s` (N·m).
    pub mean_moment_engaged_nm: Option<[f64; 3]>,
    /// Per axis, the largest |moment| of a row of `ice_load.csv` (N·m; rows not known left
    /// out).
    pub max_abs_moment_nm: [f64; 3],
    /// [start, end] (s): from first contact plus the structure's waterline entrance length
    /// over its speed (`bodies::Shape::waterline_entrance_m`) to the end of the run.
    pub engaged_window_s: Option<[f64; 2]>,
    pub particles: usize,
    pub bonds: u64,
    pub broken_bonds: u64,
    pub fragments: usize,
    pub structure_particles: usize,
    pub steps: u64,
    pub dt_s: f64,
    pub wall_s: f64,
    pub ms_per_step: f64,
    pub threads: usize,
    pub speed_m_per_s: f64,
    /// Cell-list rebuilds of the ice–ice contact search.
    pub contact_rebuilds: u64,
    /// Wall time per part of the step (s).
    pub timings: StepTimings,
    /// Where the structure's work on the ice went, at the end of the run (J).
    pub energy: EnergyBudget,
    /// Per hull panel size, the most loaded panel of the run (read at every step; its time is
    /// that of the `hull_panels.csv` row holding it, at most `run.load_every` steps later;
    /// `analysis::panels`).
    pub max_panel_pressures: Vec<PanelMax>,
    /// A power law p = C·Aᵏ through `max_panel_pressures` against the panel area a²
    /// (`analysis::panels::PressureAreaFit`); null with fewer than two sizes in contact.
    pub panel_pressure_area: Option<analysis::panels::PressureAreaFit>,
    /// A compliant structure's motion on its mount (`structure.mount`); absent for a rigid one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mount: Option<MountSummary>,
    /// The floes cut into the sheet before the first step (`ice.floes`): their number and the
    /// bonds cut between them, which the broken-bond counts include; absent for level ice.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floes: Option<crate::floes::FloeField>,
}

/// How a compliant structure moved on its mount (`summary.json` `mount`). Offsets are from
/// the carriage, from the rows of `ice_load.csv` over `mean_window_s`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct MountSummary {
    pub mass_kg: f64,
    pub natural_frequency_hz: f64,
    pub damping_ratio: f64,
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
    /// Mean offset along x (m), and what the mean longitudinal load alone would give on the
    /// spring, F̄x / k (m): the two agree once the motion is steady (mean ẍ and ẋ vanish).
    pub mean_x_m: f64,
    pub static_x_m: f64,
    pub std_x_m: f64,
    /// Largest |offset| along x over the window (m).
    pub max_abs_x_m: f64,
    /// Largest |velocity| along x relative to the carriage over the window (m/s), and that
    /// over the carriage's speed: in frequency lock-in the structure's velocity amplitude
    /// reaches about 1–1.5 times the ice's (ISO 19906 A.8.2.6.2), so the ice and the
    /// structure part and meet again once a cycle.
    pub max_abs_vx_m_per_s: f64,
    pub velocity_ratio: f64,
    /// The same across (m), 0 unless `y` is a mount direction.
    pub mean_y_m: f64,
    pub std_y_m: f64,
    pub max_abs_y_m: f64,
    /// Dominant frequency of the x offset over the window (Hz; null when none is resolved,
    /// `analysis::dominant_period`), to set against the natural frequency (lock-in) and the
    /// load's; and over the natural frequency.
    pub dominant_frequency_x_hz: Option<f64>,
    pub frequency_ratio: Option<f64>,
    /// Dominant frequency of the longitudinal load over the window (Hz), the same way.
    pub load_frequency_hz: Option<f64>,
    /// Where the ice's work on the mount went (J): the mass's kinetic energy relative to the
    /// carriage, the spring's energy, the damper's dissipation, and the rest (integration
    /// error).
    pub ice_work_j: f64,
    pub kinetic_j: f64,
    pub spring_j: f64,
    pub damping_j: f64,
    pub remainder_j: f64,
}

/// The mount's summary from the run's rows ([`MountSummary`]).
fn mount_summary(sim: &Simulation, st: &LoopState, w: [f64; 2]) -> Option<MountSummary> {
    let m = sim.mount.as_ref()?;
    let c = sim.scenario.structure.mount.as_ref()?;
    let in_window = |ys: &[f64]| -> Vec<f64> {
        st.ts
            .iter()
            .zip(ys)
            .filter(|(t, _)| **t >= w[0] && **t <= w[1])
            .map(|(_, v)| *v)
            .collect()
    };
    let max_abs = |ys: &[f64]| in_window(ys).iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let sample_dt = sim.dt * sim.scenario.run.load_every as f64;
    let frequency = |ys: &[f64]| {
        let period = analysis::dominant_period(&in_window(ys), sample_dt);
        (period.is_finite() && period > 0.0).then(|| 1.0 / period)
    };
    let k = m.stiffness_n_per_m;
    let (kinetic_j, spring_j) = (m.kinetic_j(), m.spring_j());
    let f_x = frequency(&st.mount_x);
    Some(MountSummary {
        mass_kg: c.mass_kg,
        natural_frequency_hz: c.natural_frequency_hz,
        damping_ratio: c.damping_ratio,
        stiffness_n_per_m: k,
        damping_n_s_per_m: m.damping_n_s_per_m,
        mean_x_m: analysis::window_mean(&st.ts, &st.mount_x, w[0], w[1]),
        static_x_m: analysis::window_mean(&st.ts, &st.fx, w[0], w[1]) * m.free.x / k,
        std_x_m: analysis::window_std(&st.ts, &st.mount_x, w[0], w[1]),
        max_abs_x_m: max_abs(&st.mount_x),
        max_abs_vx_m_per_s: max_abs(&st.mount_vx),
        velocity_ratio: max_abs(&st.mount_vx) / sim.structure.velocity.length(),
        mean_y_m: analysis::window_mean(&st.ts, &st.mount_y, w[0], w[1]),
        std_y_m: analysis::window_std(&st.ts, &st.mount_y, w[0], w[1]),
        max_abs_y_m: max_abs(&st.mount_y),
        dominant_frequency_x_hz: f_x,
        frequency_ratio: f_x.map(|f| f / c.natural_frequency_hz),
        load_frequency_hz: frequency(&st.fx),
        ice_work_j: m.ice_work_j,
        kinetic_j,
        spring_j,
        damping_j: m.damping_j,
        remainder_j: m.ice_work_j - kinetic_j - spring_j - m.damping_j,
    })
}

/// The most loaded hull panel of one size over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PanelMax {
    pub side_m: f64,
    /// Largest mean pressure over a panel (Pa), its force (N), hull area (m²) and time (s).
    pub pressure_pa: f64,
    pub force_n: f64,
    pub area_m2: f64,
    pub t_s: f64,
}

/// The power law through the panel sizes' largest pressures.
pub(super) fn pressure_area_fit(maxima: &[PanelMax]) -> Option<analysis::panels::PressureAreaFit> {
    let pts: Vec<(f64, f64)> = maxima.iter().map(|m| (m.side_m, m.pressure_pa)).collect();
    analysis::panels::PressureAreaFit::fit(&pts)
}

/// The panel sides of a `hull_panels.csv` header (`t_s,p_{a}m_pa,f_{a}m_n,area_{a}m_m2,…`);
/// None unless it is one [`panel_columns`] writes.
pub(super) fn panel_sides_of_header(header: &str) -> Option<Vec<f64>> {
    let sides: Vec<f64> = header
        .split(',')
        .filter_map(|c| c.strip_prefix("p_")?.strip_suffix("m_pa")?.parse().ok())
        .collect();
    (panel_columns(&sides).join(",") == header.trim_end()).then_some(sides)
}

/// Columns of `hull_panels.csv` for panel sides `sides` (m): the time, then per side the
/// pressure, force and hull area of the most loaded panel.
pub fn panel_columns(sides: &[f64]) -> Vec<String> {
    let mut c = vec!["t_s".to_string()];
    for a in sides {
        c.extend([
            format!("p_{a}m_pa"),
            format!("f_{a}m_n"),
            format!("area_{a}m_m2"),
        ]);
    }
    c
}

/// The most loaded panel of each side over the rows of `hull_panels.csv` at `path` (all of
/// the run's rows, those of earlier segments too); none where the file cannot be read.
pub(super) fn panel_maxima(path: &Path, sides: &[f64]) -> Vec<PanelMax> {
    let cols = panel_columns(sides);
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map_while(|c| c.parse().ok())
                .collect::<Vec<f64>>()
        })
        .filter(|r| r.len() == cols.len())
        .collect();
    sides
        .iter()
        .enumerate()
        .map(|(k, &side_m)| {
            let at = 1 + 3 * k;
            let best = rows
                .iter()
                .filter(|r| r[at].is_finite())
                .max_by(|a, b| a[at].total_cmp(&b[at]));
            match best {
                Some(r) => PanelMax {
                    side_m,
                    pressure_pa: r[at],
                    force_n: r[at + 1],
                    area_m2: r[at + 2],
                    t_s: r[0],
                },
                None => PanelMax {
                    side_m,
                    ..PanelMax::default()
                },
            }
        })
        .collect()
}

/// How many leading data rows of the CSV file at `path` are whole (`columns` numbers) and no
/// later than `t` (its first column): the rows a resume from time `t` keeps.
fn rows_up_to(path: &Path, columns: usize, t: f64) -> Result<u64, SimError> {
    let text = std::fs::read_to_string(path)?;
    let rows = text
        .split_inclusive('\n')
        .skip(1)
        .take_while(|line| {
            let cells: Vec<f64> = line
                .strip_suffix('\n')
                .map(|l| l.split(',').map_while(|c| c.parse().ok()).collect())
                .unwrap_or_default();
            cells.len() == columns && cells[0] <= t
        })
        .count();
    Ok(rows as u64)
}

/// Progress report to the caller.
pub struct RunProgress {
    pub step: u64,
    pub steps: u64,
    pub time_s: f64,
    pub load_n: [f64; 3],
    pub broken: u64,
    /// Wall time per step since the previous report (s): the current cost, which grows as
    /// fragments multiply contacts.
    pub wall_per_step_s: f64,
    /// Wall time per step since this segment of the run started (s).
    pub mean_wall_per_step_s: f64,
    /// Kinetic energy of the ice (J) and its fastest particle.
    pub kinetic_j: f64,
    pub max_speed_m_per_s: f64,
    pub fastest_particle: usize,
    /// Step of the latest checkpoint, if any.
    pub checkpoint_step: Option<u64>,
    /// Wall time spent in each part of the step so far (whole run, across resumes).
    pub timings: StepTimings,
    /// Ice–ice contact: pairs in contact now, candidate pairs in the Verlet list, rebuilds so far.
    pub ice_contact_pairs: usize,
    pub ice_contact_candidates: usize,
    pub ice_contact_rebuilds: u64,
    /// Ice particles evaluated against the structure's surface at the last step.
    pub structure_candidates: usize,
    /// Where the structure's work has gone so far.
    pub energy: EnergyBudget,
    /// A compliant structure's offset from its carriage (m) and velocity relative to it
    /// (m/s); None for a rigid one.
    pub mount: Option<(DVec3, DVec3)>,
}

/// Name of the checkpoint file in a run directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// Columns of `ice_load.csv`: the load, the structure's place, the bonds broken, and the
/// load's moment about the structure's origin (`Simulation::moment`).
const LOAD_COLUMNS: [&str; 10] = [
    "t_s",
    "fx_n",
    "fy_n",
    "fz_n",
    "resistance_n",
    "structure_x_m",
    "broken_bonds",
    "mx_nm",
    "my_nm",
    "mz_nm",
];

/// Columns `ice_load.csv` has after [`LOAD_COLUMNS`] for a compliant structure: its offset
/// from the carriage and its velocity relative to it, at the row's step.
const MOUNT_COLUMNS: [&str; 4] = [
    "mount_x_m",
    "mount_y_m",
    "mount_vx_m_per_s",
    "mount_vy_m_per_s",
];

/// The columns of a run's `ice_load.csv`.
fn load_columns(sim: &Simulation) -> Vec<&'static str> {
    let mut c = LOAD_COLUMNS.to_vec();
    if sim.mount.is_some() {
        c.extend(MOUNT_COLUMNS);
    }
    c
}

/// Columns of `energy.csv`: the energy budget ([`EnergyBudget`]) at each log line; NaN where a
/// term is not known (a run resumed from an older checkpoint).
pub const ENERGY_COLUMNS: [&str; 19] = [
    "t_s",
    "step",
    "structure_work_j",
    "kinetic_j",
    "water_kinetic_j",
    "bond_elastic_j",
    "fracture_j",
    "water_potential_j",
    "structure_contact_j",
    "ice_contact_j",
    "water_drag_j",
    "water_damping_j",
    "hull_crushing_j",
    "hull_friction_j",
    "hull_rebound_j",
    "fixed_edges_j",
    "added_mass_shed_j",
    "ice_friction_j",
    "remainder_j",
];

/// One row of `energy.csv`.
fn energy_row(time: f64, step: u64, e: &EnergyBudget) -> [f64; 19] {
    let d = e.dissipated.unwrap_or(Dissipated::UNKNOWN);
    let known = |x: Option<f64>| x.unwrap_or(f64::NAN);
    [
        time,
        step as f64,
        e.structure_work_j,
        e.kinetic_j,
        e.water_kinetic_j,
        e.bond_elastic_j,
        known(e.fracture_j),
        e.water_potential_j,
        known(e.structure_contact_j),
        e.ice_contact_j,
        d.water_drag_j,
        d.water_damping_j,
        d.hull_crushing_j,
        d.hull_friction_j,
        d.hull_rebound_j,
        d.fixed_edges_j,
        d.added_mass_shed_j,
        d.ice_friction_j,
        known(e.remainder_j),
    ]
}

/// `energy.csv` of a run resumed at `step`: its rows up to that step kept, the rest cut off
/// (the rows are written at log lines, so their count follows from the steps they carry). A
/// run begun by a version that did not write the file starts one.
fn resume_energy_csv(path: PathBuf, step: u64) -> Result<CsvWriter, SimError> {
    if !path.is_file() {
        return Ok(CsvWriter::create(path, &ENERGY_COLUMNS)?);
    }
    upgrade_csv(
        &path,
        &ENERGY_COLUMNS,
        "an energy.csv",
        Some(("step", step as f64)),
    )?;
    let rows = output::read_columns(&path, ["step"])
        .map(|[steps]| steps.iter().take_while(|s| **s <= step as f64).count())
        .unwrap_or(0);
    Ok(CsvWriter::resume(
        path,
        &ENERGY_COLUMNS,
        rows as u64,
        FloatFormat::default(),
    )?)
}

/// A CSV of the run begun by a version with fewer columns is rewritten with today's
/// `columns`: each value under its own name, the columns it lacked unknown (NaN), its whole
/// rows kept up to the first whose `until` column exceeds the given value (`energy.csv`: the
/// rows past the checkpoint's step go). A file with today's header is left as it is; `what`
/// names the file in the error for one that is not the run's.
fn upgrade_csv(
    path: &Path,
    columns: &[&str],
    what: &str,
    until: Option<(&str, f64)>,
) -> Result<(), SimError> {
    let text = std::fs::read_to_string(path)?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    if head == columns {
        return Ok(());
    }
    let bad = |why: &str| {
        SimError::Input(format!(
            "{}: {why}; it is not {what} icepd wrote",
            path.display()
        ))
    };
    let at = |name: &str| head.iter().position(|h| *h == name);
    let until = match until {
        Some((name, max)) => Some((
            at(name).ok_or_else(|| bad(&format!("no column \"{name}\"")))?,
            max,
        )),
        None => None,
    };
    let from: Vec<Option<usize>> = columns.iter().map(|c| at(c)).collect();
    if from.iter().all(Option::is_none) {
        return Err(bad("none of its columns is one of today's"));
    }
    let tmp = path.with_extension("csv.upgrade");
    let mut out = CsvWriter::create(&tmp, columns)?;
    for line in lines {
        let cells: Vec<f64> = line.split(',').map_while(|c| c.parse().ok()).collect();
        // A torn last row, or one past the checkpoint: the rows stop there.
        if cells.len() != head.len() || until.is_some_and(|(k, max)| cells[k] > max) {
            break;
        }
        let row: Vec<f64> = from
            .iter()
            .map(|k| k.map_or(f64::NAN, |k| cells[k]))
            .collect();
        out.write_row(&row)?;
    }
    out.finish()?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}

/// Columns of `fragments.csv`.
const FRAGMENT_COLUMNS: [&str; 8] = [
    "t_s",
    "fragments",
    "largest",
    "size_1",
    "size_2_9",
    "size_10_99",
    "size_100_999",
    "size_1000_plus",
];

/// How a run is driven beyond its scenario.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Continue the run in `dir` from its checkpoint instead of starting afresh.
    pub resume: bool,
    /// When set (by a signal handler, say), the run writes a checkpoint before its next step
    /// and returns [`RunOutcome::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Program, commit and command line for `run.json`.
    pub info: RunInfo,
}

/// How a run ended without error.
#[derive(Debug)]
pub enum RunOutcome {
    Completed(Box<RunSummary>),
    /// Stopped on request with a checkpoint at `step`.
    Interrupted {
        step: u64,
        time_s: f64,
        checkpoint: PathBuf,
    },
}

/// Kinetic energy of the ice and its fastest particle, from a pass that also checks that every
/// displacement, velocity and force is finite.
struct Health {
    kinetic_j: f64,
    max_speed: f64,
    fastest: usize,
}

/// Checks the state for a blow-up: a non-finite value anywhere, or kinetic energy beyond what
/// the structure can have put in. The ice starts at rest in floating equilibrium, so its
/// kinetic energy can only come from the work W of the structure (minus what bonds, damping
/// and breaking dissipate); the bound 2 W + ½ M v² (the whole sheet moving at the structure's
/// speed, at least 1 m/s) leaves room for the inexact contact work and is passed only by a run that is
/// creating energy, i.e. an unstable one.
fn check_health(sim: &Simulation, work_in: f64) -> Result<Health, SimError> {
    let n = sim.ice.len();
    let fields = [
        ("displacement", &sim.ice.u),
        ("velocity", &sim.ice.v),
        ("force density", &sim.ice.force),
    ];
    for (name, f) in fields {
        for k in 0..3 {
            if let Some(i) = f[k].iter().position(|x| !x.is_finite()) {
                return Err(blow_up(
                    sim,
                    Some(i),
                    format!("{name} {}", ["x", "y", "z"][k]),
                    format!("{name} is {}", f[k][i]),
                ));
            }
        }
    }
    let m = sim.ice.pmb.density * sim.ice.lattice.volume();
    let (mut ke, mut vmax2, mut fastest) = (0.0f64, 0.0f64, 0usize);
    for i in 0..n {
        let v2: f64 = (0..3).map(|k| (sim.ice.v[k][i] as f64).powi(2)).sum();
        ke += 0.5 * m * v2;
        if v2 > vmax2 {
            vmax2 = v2;
            fastest = i;
        }
    }
    // v: the structure's speed, at least 1 m/s, so that a slow structure's run is not
    // stopped by the small motions of settling or falling fragments.
    let vs = sim.structure.velocity.length().max(1.0);
    let bound = 2.0 * work_in.max(0.0) + 0.5 * m * n as f64 * vs * vs;
    if ke.is_nan() || ke > bound {
        return Err(blow_up(
            sim,
            Some(fastest),
            "kinetic energy".into(),
            format!(
                "runaway kinetic energy {ke:.4e} J, above 2 W + ½ M v² = {bound:.4e} J \
                 (work of the structure W = {work_in:.4e} J, M the ice mass, v = max(speed, 1 m/s)); fastest particle at {:.4e} m/s",
                vmax2.sqrt()
            ),
        ));
    }
    Ok(Health {
        kinetic_j: ke,
        max_speed: vmax2.sqrt(),
        fastest,
    })
}

fn blow_up(sim: &Simulation, particle: Option<usize>, quantity: String, what: String) -> SimError {
    let at = particle.map(|i| {
        let [ix, iy, iz] = sim.ice.lattice.coords(i);
        format!(
            "particle {i} (lattice {ix}, {iy}, {iz}; reference x = {:.3}, y = {:.3}, z = {:.3} m)",
            sim.xref[0][i], sim.xref[1][i], sim.xref[2][i]
        )
    });
    let ratio = sim.dt / sim.stable_dt;
    let cause = if ratio > 1.0 {
        format!(
            "the time step dt = {:.4e} s is {ratio:.2}× the stable limit {:.4e} s (accepted with --force): lower run.dt_s",
            sim.dt, sim.stable_dt
        )
    } else {
        format!(
            "the time step dt = {:.4e} s ({:.0}% of the stable limit {:.4e} s) may still be too large for the contact: lower run.safety, run.dt_s or contact.stiffness_factor",
            sim.dt,
            100.0 * ratio,
            sim.stable_dt
        )
    };
    SimError::BlowUp(Box::new(BlowUp {
        step: sim.step,
        time: sim.time,
        particle: at.unwrap_or_else(|| "the structure load".into()),
        quantity,
        what,
        cause,
        kept: String::new(),
    }))
}

/// Runs a scenario and writes its results into `dir` (see [`run_with`]).
pub fn run(
    scenario: &Scenario,
    dir: &Path,
    progress: impl FnMut(&RunProgress),
) -> Result<RunSummary, SimError> {
    match run_with(scenario, dir, &RunOptions::default(), progress)? {
        RunOutcome::Completed(s) => Ok(*s),
        RunOutcome::Interrupted { step, .. } => Err(SimError::Input(format!(
            "run stopped at step {step} without a stop request"
        ))),
    }
}

/// Removes the snapshot files an earlier run left in `dir` (damage images, VTU frames and
/// their collections, the plots), so that none of them sits next to a fresh run's results;
/// files icepd does not write are left alone.
fn remove_old_snapshots(dir: &Path) -> std::io::Result<()> {
    let ours = |sub: &str, name: &str| match sub {
        "images" => name.starts_with("damage_") && name.ends_with(".png"),
        "vtk" => {
            (name.starts_with("ice") || name.starts_with("structure"))
                && (name.ends_with(".vtu") || name.ends_with(".pvd"))
        }
        _ => matches!(
            name,
            "ice_load.png" | "ice_moment.png" | "energy.png" | "panel_pressure.png" | "mount.png"
        ),
    };
    for sub in ["images", "vtk", "plots"] {
        let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for e in entries {
            let e = e?;
            if ours(sub, &e.file_name().to_string_lossy()) && e.path().is_file() {
                std::fs::remove_file(e.path())?;
            }
        }
    }
    Ok(())
}

/// Runs (or with `opts.resume` continues) a scenario and writes its results into `dir`:
/// `ice_load.csv`, `summary.json`, `fragments.csv`, `energy.csv`, `hull_panels.csv`,
/// `plots/ice_load.png`, `plots/energy.png`, `plots/panel_pressure.png`,
/// `images/damage_{top,side}_t*.png`, `vtk/ice.pvd`, `vtk/structure.pvd`,
/// `scenario.resolved.toml`, `run.json`, and while it runs `checkpoint.bin`.
///
/// Crash safety: the CSV files get whole rows as they go, the `.pvd` collections and every
/// other file are replaced atomically, and the checkpoint is written atomically every
/// `run.checkpoint_every_steps` steps and/or `run.checkpoint_every_min` minutes and when
/// `opts.stop` is set. On a blow-up the run stops with [`SimError::BlowUp`] and the last
/// checkpoint (taken from a state that passed the same checks) is kept. The checkpoint is
/// removed when the run completes.
pub fn run_with(
    scenario: &Scenario,
    dir: &Path,
    opts: &RunOptions<'_>,
    mut progress: impl FnMut(&RunProgress),
) -> Result<RunOutcome, SimError> {
    let wall = Instant::now();
    let mut sim = Simulation::new(scenario)?;
    let res = sim.resolved();
    std::fs::create_dir_all(dir)?;
    let run = sim.scenario.run.clone();
    let vtk_dir = dir.join("vtk");
    let ckpt_path = dir.join(CHECKPOINT_FILE);
    let energy_path = dir.join("energy.csv");
    let (mut st, mut csv, mut frag_csv, mut energy_csv, mut pvd_ice, mut pvd_str, previous) =
        if opts.resume {
            if !ckpt_path.is_file() {
                return Err(SimError::Input(format!(
                    "{}: no checkpoint to resume from",
                    ckpt_path.display()
                )));
            }
            let st = read_checkpoint(dir, &mut sim)?;
            // Begun before the moment columns: those rows get them unknown.
            let load_path = dir.join("ice_load.csv");
            upgrade_csv(&load_path, &load_columns(&sim), "an ice_load.csv", None)?;
            let csv = CsvWriter::resume(
                load_path,
                &load_columns(&sim),
                st.load_rows,
                FloatFormat::default(),
            )?;
            let frag = CsvWriter::resume(
                dir.join("fragments.csv"),
                &FRAGMENT_COLUMNS,
                st.fragment_rows,
                FloatFormat::default(),
            )?;
            let pi = if run.vtk {
                Some(PvdWriter::resume(&vtk_dir, "ice", st.pvd_ice.clone())?)
            } else {
                None
            };
            let ps = if run.vtk {
                Some(PvdWriter::resume(
                    &vtk_dir,
                    "structure",
                    st.pvd_structure.clone(),
                )?)
            } else {
                None
            };
            let energy = resume_energy_csv(energy_path, sim.step)?;
            (st, csv, frag, energy, pi, ps, RunRecord::read(dir))
        } else {
            // A fresh run (possibly over an old one with --overwrite): an old checkpoint or summary
            // would describe another run.
            for stale in [CHECKPOINT_FILE, "summary.json"] {
                match std::fs::remove_file(dir.join(stale)) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e.into()),
                    _ => {}
                }
            }
            remove_old_snapshots(dir)?;
            let pi = if run.vtk {
                Some(PvdWriter::create(&vtk_dir, "ice")?)
            } else {
                None
            };
            let ps = if run.vtk {
                Some(PvdWriter::create(&vtk_dir, "structure")?)
            } else {
                None
            };
            (
                LoopState::new(&run),
                CsvWriter::create(dir.join("ice_load.csv"), &load_columns(&sim))?,
                CsvWriter::create(dir.join("fragments.csv"), &FRAGMENT_COLUMNS)?,
                CsvWriter::create(&energy_path, &ENERGY_COLUMNS)?,
                pi,
                ps,
                None,
            )
        };
    // `hull_panels.csv` has a row with each row of `ice_load.csv`. On a resume it keeps its
    // whole rows up to the checkpoint's time: a run begun by a version without it starts the
    // file at the resume, and one continued by such a version for a while has a gap there.
    let panel_cols = panel_columns(&sim.panels.sides());
    let panel_path = dir.join("hull_panels.csv");
    let mut panel_csv = if opts.resume && panel_path.is_file() {
        let rows = rows_up_to(&panel_path, panel_cols.len(), sim.time)?;
        CsvWriter::resume(&panel_path, &panel_cols, rows, FloatFormat::default())?
    } else {
        CsvWriter::create(&panel_path, &panel_cols)?
    };
    if !opts.resume {
        // The budget's first row: the state it is measured from.
        energy_csv.write_row(&energy_row(sim.time, sim.step, &sim.energy_budget(0.0)))?;
    }
    output::write_atomic(
        dir.join("scenario.resolved.toml"),
        sim.scenario.resolved_toml().as_bytes(),
    )?;
    if run.images {
        std::fs::create_dir_all(dir.join("images"))?;
    }
    let mut record = RunRecord::begin(
        &opts.info,
        sim.scenario.physics_hash(),
        sim.step,
        sim.ice.kernel().name(),
        previous,
    );
    record.write(dir)?;
    let steps = res.steps;
    let start_step = sim.step;
    let t0 = Instant::now();
    // The previous progress report: the rate in a report is that of the steps since.
    let mut last_report = (t0, start_step);
    let every_steps = run.checkpoint_every_steps;
    let every_time = (run.checkpoint_every_min > 0.0)
        .then(|| Duration::from_secs_f64(run.checkpoint_every_min * 60.0));
    let mut last_checkpoint = Instant::now();
    let mut checkpoint_step: Option<u64> = opts.resume.then_some(sim.step);
    let outcome: Result<Option<RunOutcome>, SimError> = (|| {
        loop {
            let at_interval = run.snapshot_interval_s > 0.0 && sim.time >= st.next_snapshot - 1e-12;
            let at_listed = st
                .extra_times
                .first()
                .is_some_and(|t| sim.time >= t - 1e-12);
            if at_interval || at_listed {
                sim.finish_kick();
                st.last_fragments =
                    snapshot(&sim, dir, &mut pvd_ice, &mut pvd_str, &mut frag_csv)? as u64;
                while run.snapshot_interval_s > 0.0 && st.next_snapshot <= sim.time + 1e-12 {
                    st.next_snapshot += run.snapshot_interval_s;
                }
                while st
                    .extra_times
                    .first()
                    .is_some_and(|t| sim.time >= t - 1e-12)
                {
                    st.extra_times.remove(0);
                }
            }
            if sim.step >= steps {
                sim.finish_kick();
                return Ok(None);
            }
            let stop = opts.stop.is_some_and(|s| s.load(Ordering::SeqCst));
            let due_steps = every_steps > 0 && sim.step > start_step && sim.step % every_steps == 0;
            let due_time = every_time.is_some_and(|d| last_checkpoint.elapsed() >= d);
            if stop || due_steps || due_time {
                sim.finish_kick();
                // Only a state that passes the blow-up checks becomes the checkpoint.
                check_health(&sim, st.work_in)?;
                st.load_rows = csv.rows();
                st.fragment_rows = frag_csv.rows();
                st.pvd_ice = pvd_ice
                    .as_ref()
                    .map(|p| p.frames().to_vec())
                    .unwrap_or_default();
                st.pvd_structure = pvd_str
                    .as_ref()
                    .map(|p| p.frames().to_vec())
                    .unwrap_or_default();
                let mut saved = st.clone();
                saved.wall_before_s += wall.elapsed().as_secs_f64();
                saved.loop_before_s += t0.elapsed().as_secs_f64();
                // Rows and frames must be on disk before the checkpoint that counts them.
                csv.sync()?;
                frag_csv.sync()?;
                energy_csv.sync()?;
                write_checkpoint(dir, &sim, &saved)?;
                checkpoint_step = Some(sim.step);
                last_checkpoint = Instant::now();
                if stop {
                    return Ok(Some(RunOutcome::Interrupted {
                        step: sim.step,
                        time_s: sim.time,
                        checkpoint: ckpt_path.clone(),
                    }));
                }
            }
            // The step's last half kick waits for the next step's first pass unless
            // something below reads the velocities (`finish_kick`).
            // The hull panels are read at every step (`record_panels`), so that no peak
            // falls between two rows.
            let f = sim.step_deferring_kick();
            if !(f[0].is_finite() && f[1].is_finite() && f[2].is_finite()) {
                sim.finish_kick();
                return Err(blow_up(
                    &sim,
                    None,
                    "ice load".into(),
                    format!("non-finite ice load ({}, {}, {}) N", f[0], f[1], f[2]),
                ));
            }
            let vs = sim.structure_velocity();
            st.work_in -= (f[0] * vs.x + f[1] * vs.y + f[2] * vs.z) * sim.dt;
            if st.first_contact.is_none() && (f[0] != 0.0 || f[1] != 0.0 || f[2] != 0.0) {
                st.first_contact = Some(sim.time);
            }
            analysis::panels::keep_most_loaded(&mut st.panel_peak, &sim.panel_loads);
            st.max_res = st.max_res.max(-f[0]);
            st.max_vert = st.max_vert.max(f[2]);
            // NaN (unknown since an old checkpoint) stays NaN: f64::min would drop it.
            if !st.min_vert.is_nan() {
                st.min_vert = st.min_vert.min(f[2]);
            }
            for k in 0..3 {
                st.acc[k] += f[k];
                st.acc_moment[k] += sim.moment[k];
            }
            st.acc_n += 1;
            let row_due = sim.step % run.load_every as u64 == 0 || sim.step == steps;
            let log_due = sim.step % run.log_every as u64 == 0 || sim.step == steps;
            let health = if row_due || log_due {
                sim.finish_kick();
                // Before the row is written, so the CSV never gets a row of a blown-up state.
                Some(check_health(&sim, st.work_in)?)
            } else {
                None
            };
            if row_due {
                let n = st.acc_n as f64;
                let m = [st.acc[0] / n, st.acc[1] / n, st.acc[2] / n];
                let moment = st.acc_moment.map(|a| a / n);
                let mut row = vec![
                    sim.time,
                    m[0],
                    m[1],
                    m[2],
                    -m[0],
                    sim.structure_origin().x,
                    sim.ice.bonds_broken() as f64,
                ];
                row.extend(moment);
                if let Some(mount) = &sim.mount {
                    let (o, v) = (mount.offset, mount.velocity);
                    row.extend([o.x, o.y, v.x, v.y]);
                    st.mount_x.push(o.x);
                    st.mount_y.push(o.y);
                    st.mount_vx.push(v.x);
                }
                csv.write_row(&row)?;
                let mut row = vec![sim.time];
                for l in &st.panel_peak {
                    row.extend([l.pressure_pa, l.force_n, l.area_m2]);
                }
                panel_csv.write_row(&row)?;
                st.panel_peak.clear();
                st.ts.push(sim.time);
                st.fx.push(m[0]);
                st.fy.push(m[1]);
                st.fz.push(m[2]);
                for k in 0..3 {
                    st.moment[k].push(moment[k]);
                }
                st.acc = [0.0; 3];
                st.acc_moment = [0.0; 3];
                st.acc_n = 0;
            }
            if let (true, Some(h)) = (log_due, health) {
                let energy = sim.energy_budget(st.work_in);
                energy_csv.write_row(&energy_row(sim.time, sim.step, &energy))?;
                progress(&RunProgress {
                    kinetic_j: h.kinetic_j,
                    max_speed_m_per_s: h.max_speed,
                    fastest_particle: h.fastest,
                    checkpoint_step,
                    step: sim.step,
                    steps,
                    time_s: sim.time,
                    load_n: f,
                    broken: sim.ice.bonds_broken(),
                    wall_per_step_s: last_report.0.elapsed().as_secs_f64()
                        / (sim.step - last_report.1).max(1) as f64,
                    mean_wall_per_step_s: t0.elapsed().as_secs_f64()
                        / (sim.step - start_step).max(1) as f64,
                    timings: sim.timings,
                    ice_contact_pairs: sim.ice_contact.pairs,
                    ice_contact_candidates: sim.ice_contact.candidates(),
                    ice_contact_rebuilds: sim.ice_contact.rebuilds,
                    structure_candidates: sim.structure_contact.evaluated,
                    energy,
                    mount: sim.mount.as_ref().map(|m| (m.offset, m.velocity)),
                });
                last_report = (Instant::now(), sim.step);
            }
        }
    })();
    let segment_wall = wall.elapsed().as_secs_f64();
    match outcome {
        Err(mut e) => {
            let kept = match checkpoint_step {
                Some(s) => format!(
                    "the last good checkpoint (step {s}) is kept: {}",
                    ckpt_path.display()
                ),
                None => "no checkpoint had been written yet".to_string(),
            };
            let status = if let SimError::BlowUp(b) = &mut e {
                b.kept = kept;
                "blew up"
            } else {
                "failed"
            };
            record.end(status, sim.step, segment_wall, Some(e.to_string()));
            // The error is what matters; a record that cannot be written must not hide it.
            let _ = record.write(dir);
            Err(e)
        }
        Ok(Some(interrupted)) => {
            record.end("interrupted", sim.step, segment_wall, None);
            record.write(dir)?;
            Ok(interrupted)
        }
        Ok(None) => {
            csv.finish()?;
            frag_csv.finish()?;
            energy_csv.finish()?;
            panel_csv.finish()?;
            let summary = finish_summary(&sim, dir, &res, &st, wall, t0);
            plot_loads(dir, &st.ts, &st.fx, &st.fy, &st.fz)?;
            let [mx, my, mz] = &st.moment;
            plot_moments(dir, &st.ts, [mx, my, mz])?;
            if sim.mount.is_some() {
                plot_mount(dir, &st.ts, &st.mount_x, &st.mount_y)?;
            }
            plot_energy(dir)?;
            plot_panel_pressures(dir, &summary.max_panel_pressures)?;
            let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
            output::write_atomic(dir.join("summary.json"), json.as_bytes())?;
            // The results are final; the checkpoint is as large as the state, so it goes.
            match std::fs::remove_file(&ckpt_path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e.into()),
                _ => {}
            }
            record.end("completed", sim.step, segment_wall, None);
            record.write(dir)?;
            Ok(RunOutcome::Completed(Box::new(summary)))
        }
    }
}

fn finish_summary(
    sim: &Simulation,
    dir: &Path,
    res: &Resolved,
    st: &LoopState,
    wall: Instant,
    t0: Instant,
) -> RunSummary {
    let run = &sim.scenario.run;
    let w0 = st.first_contact.unwrap_or(sim.time) + run.mean_window_start_s;
    let w1 = sim.time;
    let res_series: Vec<f64> = st.fx.iter().map(|v| -v).collect();
    let panel_maxima = panel_maxima(&dir.join("hull_panels.csv"), &sim.panels.sides());
    let window: Vec<f64> = st
        .ts
        .iter()
        .zip(&res_series)
        .filter(|(t, _)| **t >= w0)
        .map(|(_, v)| *v)
        .collect();
    let sample_dt = sim.dt * run.load_every as f64;
    let engaged = engaged_window(sim, st.first_contact, &st.ts);
    let magnitude = analysis::load_magnitude(&st.ts, [&st.fx, &st.fy, &st.fz], [w0, w1], engaged);
    RunSummary {
        title: sim.scenario.title.clone(),
        physics_revision: crate::PHYSICS_REVISION,
        mean_resistance_n: analysis::window_mean(&st.ts, &res_series, w0, w1),
        max_resistance_n: st.max_res,
        resistance_std_n: analysis::window_std(&st.ts, &res_series, w0, w1),
        resistance_std_engaged_n: engaged
            .map(|[a, b]| analysis::window_std(&st.ts, &res_series, a, b)),
        mean_lateral_n: analysis::window_mean(&st.ts, &st.fy, w0, w1),
        mean_vertical_n: analysis::window_mean(&st.ts, &st.fz, w0, w1),
        max_vertical_n: st.max_vert,
        min_vertical_n: st.min_vert,
        load_period_s: analysis::dominant_period(&window, sample_dt),
        resistance_peaks: analysis::peak_summary(&st.ts, &res_series, w0, w1),
        lindqvist_resistance_n: sim.lindqvist_resistance(),
        riska_resistance_n: is_ship(&sim.scenario).then(|| riska_resistance(&sim.scenario)),
        mean_window_s: [w0, w1],
        mean_window: "from the first structure-ice contact to the end of the run".into(),
        mean_resistance_engaged_n: engaged
            .map(|[a, b]| analysis::window_mean(&st.ts, &res_series, a, b)),
        mean_vertical_engaged_n: engaged.map(|[a, b]| analysis::window_mean(&st.ts, &st.fz, a, b)),
        mean_load_magnitude_n: magnitude.mean_n,
        mean_load_magnitude_engaged_n: magnitude.mean_engaged_n,
        max_load_magnitude_n: magnitude.max_n,
        mean_moment_nm: std::array::from_fn(|k| {
            analysis::window_mean(&st.ts, &st.moment[k], w0, w1)
        }),
        mean_moment_engaged_nm: engaged.map(|[a, b]| {
            std::array::from_fn(|k| analysis::window_mean(&st.ts, &st.moment[k], a, b))
        }),
        max_abs_moment_nm: st
            .moment
            .each_ref()
            .map(|m| m.iter().fold(0.0, |a: f64, v| a.max(v.abs()))),
        engaged_window_s: engaged,
        particles: res.particles,
        bonds: res.bonds,
        broken_bonds: sim.ice.bonds_broken(),
        fragments: st.last_fragments as usize,
        structure_particles: res.structure_particles,
        steps: sim.step,
        dt_s: sim.dt,
        wall_s: st.wall_before_s + wall.elapsed().as_secs_f64(),
        ms_per_step: 1e3 * (st.loop_before_s + t0.elapsed().as_secs_f64()) / sim.step.max(1) as f64,
        threads: rayon::current_num_threads(),
        speed_m_per_s: sim.structure.velocity.x,
        contact_rebuilds: sim.ice_contact.rebuilds,
        timings: sim.timings,
        energy: sim.energy_budget(st.work_in),
        panel_pressure_area: pressure_area_fit(&panel_maxima),
        max_panel_pressures: panel_maxima,
        mount: mount_summary(sim, st, [w0, w1]),
        floes: sim.floe_field,
    }
}

/// The window in which the structure's whole waterline breadth is in the ice: from first
/// contact plus the waterline entrance length over the speed to the end of the run; None
/// without contact, speed, or 10 load samples in it.
fn engaged_window(sim: &Simulation, first_contact: Option<f64>, ts: &[f64]) -> Option<[f64; 2]> {
    let speed = sim.structure.velocity.length();
    let t0 = first_contact? + sim.structure.shape.waterline_entrance_m() / speed;
    let t1 = sim.time;
    let samples = ts.iter().filter(|t| **t >= t0 && **t <= t1).count();
    (speed > 0.0 && t0.is_finite() && samples >= 10).then_some([t0, t1])
}

#[cfg(test)]
mod resume_rows_tests {
    use super::*;

    /// A resume keeps the whole rows up to the checkpoint's time: not a row past it, not a
    /// torn or short one, and every earlier one even where rows are missing before it (a gap
    /// left by a version that did not write the file).
    #[test]
    fn rows_up_to_keeps_the_whole_rows_until_the_checkpoint() {
        let p = std::env::temp_dir().join(format!("icepd-rows-up-to-{}.csv", std::process::id()));
        std::fs::write(&p, "t_s,a,b\n0.1,1,2\n0.2,1,2\n0.9,1,2\n1.5,1,2\n2.0,1").unwrap();
        assert_eq!(rows_up_to(&p, 3, 1.0).unwrap(), 3);
        assert_eq!(rows_up_to(&p, 3, 0.9).unwrap(), 3);
        assert_eq!(rows_up_to(&p, 3, 5.0).unwrap(), 4, "the torn last row goes");
        assert_eq!(rows_up_to(&p, 3, 0.0).unwrap(), 0);
        std::fs::write(&p, "t_s,a,b\n0.1,1,2\n9,9\n0.3,1,2\n").unwrap();
        assert_eq!(
            rows_up_to(&p, 3, 1.0).unwrap(),
            1,
            "rows stop at a short one"
        );
        std::fs::remove_file(&p).unwrap();
    }
}
