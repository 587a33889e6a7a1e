//! Checkpoints of a run: what the time loop carries across an interruption, written and read back.

use super::*;

/// Everything of the time loop beyond the [`Simulation`] that a checkpoint must carry so that a
/// resumed run writes exactly what an uninterrupted one would.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct LoopState {
    /// Load summed since the last CSV row, and the number of steps in it.
    pub(super) acc: [f64; 3],
    pub(super) acc_n: u64,
    /// The load series written so far (for the summary and plot).
    pub(super) ts: Vec<f64>,
    pub(super) fx: Vec<f64>,
    pub(super) fy: Vec<f64>,
    pub(super) fz: Vec<f64>,
    pub(super) first_contact: Option<f64>,
    pub(super) max_res: f64,
    pub(super) max_vert: f64,
    /// Most downward vertical load of a step (N); NaN when the run was resumed from a checkpoint
    /// of format 6 or older, which did not carry it.
    pub(super) min_vert: f64,
    pub(super) next_snapshot: f64,
    /// Listed snapshot times still ahead, sorted.
    pub(super) extra_times: Vec<f64>,
    pub(super) last_fragments: u64,
    /// Work done by the structure on the ice so far (J), for the runaway-energy check.
    pub(super) work_in: f64,
    /// Wall time, time-loop time and steps of earlier segments of this run.
    pub(super) wall_before_s: f64,
    pub(super) loop_before_s: f64,
    pub(super) load_rows: u64,
    pub(super) fragment_rows: u64,
    pub(super) pvd_ice: Vec<(f64, String)>,
    pub(super) pvd_structure: Vec<(f64, String)>,
    /// Per panel size, the most loaded hull panel since the last CSV row (empty at a row).
    pub(super) panel_peak: Vec<crate::analysis::panels::PanelLoad>,
    /// A compliant structure's offset from its carriage at each row (m; empty without a
    /// mount).
    pub(super) mount_x: Vec<f64>,
    pub(super) mount_y: Vec<f64>,
    /// Its velocity relative to the carriage along x at each row (m/s).
    pub(super) mount_vx: Vec<f64>,
    /// The load's moment about the structure's origin summed since the last CSV row (N·m;
    /// NaN for a span resumed from a checkpoint of format 9 or older, which did not carry it).
    pub(super) acc_moment: [f64; 3],
    /// The moment at each row written so far (N·m; NaN for rows of such a span and before).
    pub(super) moment: [Vec<f64>; 3],
}

impl LoopState {
    pub(super) fn new(run: &crate::scenario::RunConfig) -> Self {
        let mut extra_times = run.snapshot_times_s.clone();
        extra_times.sort_by(f64::total_cmp);
        LoopState {
            acc: [0.0; 3],
            acc_n: 0,
            ts: Vec::new(),
            fx: Vec::new(),
            fy: Vec::new(),
            fz: Vec::new(),
            first_contact: None,
            max_res: 0.0,
            max_vert: f64::NEG_INFINITY,
            min_vert: f64::INFINITY,
            next_snapshot: 0.0,
            extra_times,
            last_fragments: 0,
            work_in: 0.0,
            wall_before_s: 0.0,
            loop_before_s: 0.0,
            load_rows: 0,
            fragment_rows: 0,
            pvd_ice: Vec::new(),
            pvd_structure: Vec::new(),
            panel_peak: Vec::new(),
            mount_x: Vec::new(),
            mount_y: Vec::new(),
            mount_vx: Vec::new(),
            acc_moment: [0.0; 3],
            moment: [Vec::new(), Vec::new(), Vec::new()],
        }
    }

    fn write<W: Write>(&self, e: &mut Encoder<W>) -> std::io::Result<()> {
        for a in self.acc {
            e.f64(a)?;
        }
        e.u64(self.acc_n)?;
        for v in [&self.ts, &self.fx, &self.fy, &self.fz] {
            e.f64s(v)?;
        }
        e.opt_f64(self.first_contact)?;
        e.f64(self.max_res)?;
        e.f64(self.max_vert)?;
        e.f64(self.next_snapshot)?;
        e.f64s(&self.extra_times)?;
        e.u64(self.last_fragments)?;
        e.f64(self.work_in)?;
        e.f64(self.wall_before_s)?;
        e.f64(self.loop_before_s)?;
        e.u64(self.load_rows)?;
        e.u64(self.fragment_rows)?;
        for frames in [&self.pvd_ice, &self.pvd_structure] {
            e.u64(frames.len() as u64)?;
            for (t, f) in frames {
                e.f64(*t)?;
                e.str(f)?;
            }
        }
        Ok(())
    }

    fn read<R: Read>(d: &mut Decoder<R>) -> Result<Self, CheckpointError> {
        let acc = [d.f64()?, d.f64()?, d.f64()?];
        let acc_n = d.u64()?;
        let (ts, fx, fy, fz) = (d.f64s()?, d.f64s()?, d.f64s()?, d.f64s()?);
        if fx.len() != ts.len() || fy.len() != ts.len() || fz.len() != ts.len() {
            return Err(CheckpointError::Corrupt("load series lengths".into()));
        }
        let first_contact = d.opt_f64()?;
        let max_res = d.f64()?;
        let max_vert = d.f64()?;
        let next_snapshot = d.f64()?;
        let extra_times = d.f64s()?;
        let last_fragments = d.u64()?;
        let work_in = d.f64()?;
        let wall_before_s = d.f64()?;
        let loop_before_s = d.f64()?;
        let load_rows = d.u64()?;
        let fragment_rows = d.u64()?;
        let mut frames = [Vec::new(), Vec::new()];
        for f in &mut frames {
            let n = d.u64()?;
            for _ in 0..n {
                let t = d.f64()?;
                f.push((t, d.str()?));
            }
        }
        let [pvd_ice, pvd_structure] = frames;
        Ok(LoopState {
            acc,
            acc_n,
            ts,
            fx,
            fy,
            fz,
            first_contact,
            max_res,
            max_vert,
            // Written after the rest of the payload (format 7), read by `read_checkpoint`.
            min_vert: f64::NAN,
            next_snapshot,
            extra_times,
            last_fragments,
            work_in,
            wall_before_s,
            loop_before_s,
            load_rows,
            fragment_rows,
            pvd_ice,
            pvd_structure,
            // Written after the rest of the payload (format 6), read by `read_checkpoint`.
            panel_peak: Vec::new(),
            // Written after the rest of the payload (format 8), read by `read_checkpoint`.
            mount_x: Vec::new(),
            mount_y: Vec::new(),
            mount_vx: Vec::new(),
            // Written after the rest of the payload (format 10), read by `read_checkpoint`.
            acc_moment: [f64::NAN; 3],
            moment: [Vec::new(), Vec::new(), Vec::new()],
        })
    }
}

/// Writes the checkpoint `dir/checkpoint.bin` of the run at its current step.
pub(super) fn write_checkpoint(
    dir: &Path,
    sim: &Simulation,
    st: &LoopState,
) -> Result<u64, SimError> {
    let path = dir.join(CHECKPOINT_FILE);
    let n = checkpoint::save(&path, sim.scenario.physics_hash(), |e| {
        e.str(env!("CARGO_PKG_VERSION"))?;
        e.str(&sim.scenario.physics_toml())?;
        e.f64(sim.dt)?;
        e.u64(sim.step)?;
        e.f64(sim.time)?;
        for l in sim.load {
            e.f64(l)?;
        }
        let t = &sim.timings;
        for v in [
            t.integrate_s,
            t.bonds_s,
            t.body_forces_s,
            t.structure_contact_s,
            t.ice_contact_s,
        ] {
            e.f64(v)?;
        }
        sim.ice.write_state(e)?;
        sim.ice_contact.write_state(e)?;
        st.write(e)?;
        // Format 2.
        e.f64(sim.fracture_j)?;
        // Formats 3 (the first five), 4 (the fixed edges' share) and 5 (the added mass shed).
        let mut d = sim.dissipated;
        for v in d.fields_mut() {
            e.f64(*v)?;
        }
        // Format 6: the hull panels' maxima since the last row.
        e.u64(st.panel_peak.len() as u64)?;
        for p in &st.panel_peak {
            for v in [p.side_m, p.pressure_pa, p.force_n, p.area_m2] {
                e.f64(v)?;
            }
        }
        // Format 7: the most downward vertical load so far.
        e.f64(st.min_vert)?;
        // Format 8: a compliant structure's mount and its offsets at the rows (only with a
        // mount, which the scenario, and so the checkpoint's hash, says).
        if let Some(m) = &sim.mount {
            for v in m.state() {
                e.f64(v)?;
            }
            e.f64s(&st.mount_x)?;
            e.f64s(&st.mount_y)?;
            e.f64s(&st.mount_vx)?;
        }
        // Format 9: the ice–ice friction's tally.
        e.f64(sim.dissipated.ice_friction_j)?;
        // Format 10: the load's moment, summed since the last row and at each row.
        for k in 0..3 {
            e.f64(st.acc_moment[k])?;
            e.f64s(&st.moment[k])?;
        }
        Ok(())
    })?;
    Ok(n)
}

/// The simulation saved in `dir/checkpoint.bin` by a run of `scenario`, ready to step on
/// (`icepd bench --case ship --from DIR` times the late steps of a run this way). The per-part
/// timings are those of the run so far.
pub fn load_checkpoint(dir: &Path, scenario: &Scenario) -> Result<Simulation, SimError> {
    let mut sim = Simulation::new(scenario)?;
    read_checkpoint(dir, &mut sim)?;
    Ok(sim)
}

/// Why a checkpoint written with scenario hash `hash` and (physics) scenario text `toml` is not
/// one of `scenario`: the keys that differ, or another physics revision; None if it is. A
/// checkpoint of the same run named otherwise (a strength for the critical stretch it resolves
/// to, [`Scenario::same_run_as`]) is one of `scenario`, as long as this build's physics
/// revision wrote it (its hash is that of its own text).
pub fn checkpoint_mismatch(hash: u64, toml: &str, scenario: &Scenario) -> Option<String> {
    let given = scenario.physics_toml();
    if hash == scenario.physics_hash() && toml == given {
        return None;
    }
    if let Ok(held) = Scenario::from_toml(toml) {
        if hash == held.physics_hash() && held.same_run_as(scenario) {
            return None;
        }
    }
    let diff = checkpoint::scenario_diff(toml, &given);
    Some(if diff.is_empty() {
        format!(
            "same scenario, but written by code of another physics revision (this build: {})",
            crate::PHYSICS_REVISION
        )
    } else {
        diff.join("; ")
    })
}

/// The step a run's checkpoint was written at, after checking the file is whole (length and
/// CRC). The payload starts with the program version, the scenario, the time step and the step
/// (see `write_checkpoint`).
pub fn checkpoint_step(path: &Path) -> Result<u64, CheckpointError> {
    checkpoint::verify(path)?;
    let (_, mut d) = checkpoint::open_payload(path)?;
    let _version = d.str()?;
    let _toml = d.str()?;
    let _dt = d.f64()?;
    d.u64()
}

/// Reads `dir/checkpoint.bin` into a simulation freshly built from the same scenario.
pub(super) fn read_checkpoint(dir: &Path, sim: &mut Simulation) -> Result<LoopState, SimError> {
    let path = dir.join(CHECKPOINT_FILE);
    let st = checkpoint::load(&path, |d, header| {
        let _version = d.str()?;
        let toml = d.str()?;
        if let Some(why) = checkpoint_mismatch(header.scenario_hash, &toml, &sim.scenario) {
            return Err(CheckpointError::Mismatch(format!(
                "the scenario has changed since the checkpoint ({why})"
            )));
        }
        let dt = d.f64()?;
        if dt.to_bits() != sim.dt.to_bits() {
            return Err(CheckpointError::Mismatch(format!(
                "time step {dt:e} s, this run has {:e} s",
                sim.dt
            )));
        }
        sim.step = d.u64()?;
        sim.time = d.f64()?;
        for l in &mut sim.load {
            *l = d.f64()?;
        }
        let t = &mut sim.timings;
        for v in [
            &mut t.integrate_s,
            &mut t.bonds_s,
            &mut t.body_forces_s,
            &mut t.structure_contact_s,
            &mut t.ice_contact_s,
        ] {
            *v = d.f64()?;
        }
        sim.ice.read_state(d)?;
        if let Some(e) = &mut sim.exposure {
            e.reset();
        }
        if let Some(w) = &mut sim.water_faces {
            w.reset();
        }
        sim.ice_contact.read_state(d)?;
        let mut st = LoopState::read(d)?;
        sim.fracture_j = if header.version >= 2 {
            d.f64()?
        } else {
            f64::NAN
        };
        sim.dissipated = Dissipated::UNKNOWN;
        let tallies = match header.version {
            0..=2 => 0,
            3 => 5,
            4 => 6,
            _ => 7,
        };
        for v in sim.dissipated.fields_mut().into_iter().take(tallies) {
            *v = d.f64()?;
        }
        if header.version == 4 {
            // Format 4 came before the added mass, so nothing was shed.
            sim.dissipated.added_mass_shed_j = 0.0;
        }
        if (3..=8).contains(&header.version) {
            // Before format 9 there was no ice–ice friction (and a scenario with it has a hash
            // no older checkpoint matches); format 9 reads it at the payload's end.
            sim.dissipated.ice_friction_j = 0.0;
        }
        // Before format 6 the panels were read at the rows only: the span resumed in starts
        // empty, and its row holds the most loaded panel of the steps after the resume.
        if header.version >= 6 {
            let n = d.u64()?;
            if n > 64 {
                return Err(CheckpointError::Corrupt(format!("{n} hull panel sizes")));
            }
            for _ in 0..n {
                let mut v = [0.0; 4];
                for x in &mut v {
                    *x = d.f64()?;
                }
                st.panel_peak.push(PanelLoad {
                    side_m: v[0],
                    pressure_pa: v[1],
                    force_n: v[2],
                    area_m2: v[3],
                });
            }
        }
        if header.version >= 7 {
            st.min_vert = d.f64()?;
        }
        if let Some(m) = &mut sim.mount {
            // Mounts came with format 8: an older checkpoint cannot be of a scenario with one.
            if header.version < 8 {
                return Err(CheckpointError::Mismatch(format!(
                    "format {} has no structure mount",
                    header.version
                )));
            }
            let mut state = [0.0; 18];
            for v in &mut state {
                *v = d.f64()?;
            }
            m.set_state(&state);
            st.mount_x = d.f64s()?;
            st.mount_y = d.f64s()?;
            st.mount_vx = d.f64s()?;
            if [&st.mount_x, &st.mount_y, &st.mount_vx]
                .iter()
                .any(|v| v.len() != st.ts.len())
            {
                return Err(CheckpointError::Corrupt("mount series lengths".into()));
            }
        }
        if header.version >= 9 {
            sim.dissipated.ice_friction_j = d.f64()?;
        }
        if header.version >= 10 {
            for k in 0..3 {
                st.acc_moment[k] = d.f64()?;
                st.moment[k] = d.f64s()?;
            }
            if st.moment.iter().any(|m| m.len() != st.ts.len()) {
                return Err(CheckpointError::Corrupt("moment series lengths".into()));
            }
        } else {
            // Before format 10 the moment was not recorded: unknown up to the next row.
            st.moment = std::array::from_fn(|_| vec![f64::NAN; st.ts.len()]);
        }
        Ok(st)
    })?;
    // Current positions are derived state: x + u, exactly as `step` computes them.
    for k in 0..3 {
        let (p, x, u) = (&mut sim.pos[k], &sim.xref[k], &sim.ice.u[k]);
        for ((p, x), u) in p.iter_mut().zip(x).zip(u) {
            *p = x + u;
        }
    }
    Ok(st)
}
