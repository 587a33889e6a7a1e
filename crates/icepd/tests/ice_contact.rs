//! Ice–ice contact: the Verlet-list search against a brute-force evaluation over all pairs,
//! while particles drift (list reuse between rebuilds), bonds break between rebuilds, and
//! some particles are displaced by more than a horizon (pairs that were never bonded) and fly
//! fast enough to be searched on their own between rebuilds.

use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::contact::{ContactParams, IceContact};
use icepd::integrator::MotionBound;
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;

const DX: f64 = 0.1;

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn brute_force(body: &PdBody, pos: &[Vec<Real>; 3], p: &ContactParams) -> (Vec<[f64; 3]>, usize) {
    let n = body.len();
    let range = icepd::contact::ice_ice_range(p, DX, body.pmb.s0_compression);
    let c_sh = p.stiffness_factor * body.micro_modulus;
    let vol = DX * DX * DX;
    let mut f = vec![[0.0f64; 3]; n];
    let mut pairs = 0;
    for i in 0..n {
        for j in i + 1..n {
            let d: Vec<f64> = (0..3).map(|k| (pos[k][i] - pos[k][j]) as f64).collect();
            let r = d.iter().map(|a| a * a).sum::<f64>().sqrt();
            if r >= range || r == 0.0 || body.bond_between(i, j) == Some(true) {
                continue;
            }
            pairs += 1;
            let s = c_sh * (1.0 - r / range) / r * vol;
            for k in 0..3 {
                f[i][k] += d[k] * s;
                f[j][k] -= d[k] * s;
            }
        }
    }
    (f, pairs)
}

/// A sheet of paper ice, m = 3.015, no corrections.
fn sheet(dims: [usize; 3]) -> (Lattice, PdBody) {
    let l = Lattice::new(dims, DX, [0.0; 3]);
    let body = PdBody::new(
        l.clone(),
        Pmb::paper_ice(3.015 * DX),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    (l, body)
}

/// Current positions x + u.
fn positions(l: &Lattice, body: &PdBody) -> [Vec<Real>; 3] {
    std::array::from_fn(|k| {
        (0..l.len())
            .map(|i| l.position(i)[k] as Real + body.u[k][i])
            .collect()
    })
}

#[test]
fn verlet_list_contact_matches_brute_force_over_all_pairs() {
    let (l, mut body) = sheet([12, 10, 3]);
    let n = l.len();
    let params = ContactParams {
        skin_factor: 0.5,
        ..ContactParams::default()
    };
    let mut rng = Lcg(2024);
    // Break 30% of the bonds of the left half.
    let mut bonds = Vec::new();
    body.for_each_bond(|oi, i, j| bonds.push((oi, i, j)));
    for &(oi, i, _) in &bonds {
        if l.coords(i)[0] < 6 && rng.next() < -0.4 {
            body.break_bond(oi, i);
        }
    }
    // A few particles thrown far across the sheet (never-bonded pairs come into contact).
    let thrown: Vec<usize> = (0..n).filter(|&i| l.coords(i)[0] == 0).take(12).collect();
    let mut contact = IceContact::new(n);
    let mut total_pairs = 0;
    let mut rebuilds_seen = 0;
    let mut fast_steps = 0;
    let mut motion = MotionBound::new(n);
    let mut last = positions(&l, &body);
    let mut quiet = 0;
    for step in 0..60 {
        // Drift: everyone jitters by up to 0.004 dx per step; thrown particles fly along +x
        // at 0.06 dx per step, so the list is rebuilt often and reused in between.
        for k in 0..3 {
            for i in 0..n {
                body.u[k][i] += (0.004 * DX * rng.next()) as Real;
            }
        }
        for &i in &thrown {
            body.u[0][i] += (0.06 * DX) as Real;
            body.u[2][i] = (0.5 * DX * (step as f64 * 0.3).sin()) as Real;
        }
        if step % 20 == 19 {
            // The whole sheet drifts by more than half the skin: more particles than the
            // fast path takes, so the list is rebuilt.
            for i in 0..n {
                body.u[1][i] += (0.3 * DX) as Real;
            }
        }
        if step == 30 {
            // Bonds that break between rebuilds must be picked up at once.
            for &(oi, i, _) in bonds.iter().filter(|b| l.coords(b.1)[0] >= 8).take(200) {
                body.break_bond(oi, i);
            }
        }
        let pos = positions(&l, &body);
        motion.advance(&last, &pos);
        last = pos.clone();
        body.force.fill(0.0);
        contact.apply(&mut body, &pos, &params, Some(&motion), 1e-4);
        quiet += contact.quiet_blocks;
        let (fref, pairs) = brute_force(&body, &pos, &params);
        assert_eq!(contact.pairs, pairs, "step {step}: pairs in contact");
        total_pairs += pairs;
        let scale = fref
            .iter()
            .flat_map(|f| f.iter())
            .fold(1e-30f64, |m, v| m.max(v.abs()));
        for (i, fr) in fref.iter().enumerate() {
            for (k, frk) in fr.iter().enumerate() {
                let d = (body.force[k][i] as f64 - frk).abs();
                assert!(
                    d <= 1e-5 * scale,
                    "step {step}, particle {i}: {d} of {scale}"
                );
            }
        }
        rebuilds_seen = contact.rebuilds;
        if contact.fast > 0 {
            fast_steps += 1;
        }
    }
    println!(
        "{total_pairs} contact pairs over 60 steps, {rebuilds_seen} rebuilds, {fast_steps} steps with fast particles searched on their own, {quiet} quiet blocks not read"
    );
    assert!(
        quiet > 10,
        "blocks must be skipped on their motion bound ({quiet})"
    );
    assert!(total_pairs > 500, "the test must exercise contact");
    assert!(
        (3..30).contains(&rebuilds_seen),
        "the list must be both rebuilt and reused ({rebuilds_seen} rebuilds)"
    );
    assert!(
        fast_steps > 20,
        "the thrown particles must go through the fast path ({fast_steps} steps)"
    );
}

/// The trimmed grid (its box set by all but the outermost points, the rest clamped into the
/// border cells) still lists every point within one cell of a query point, for points far
/// outside the box too: pairs of outliers close to each other, and outliers just off an edge.
#[test]
fn trimmed_cell_grid_finds_every_neighbour_of_outliers() {
    use icepd::contact::CellGrid;
    let mut rng = Lcg(7);
    let mut pts: Vec<[f64; 3]> = (0..6000)
        .map(|_| [3.0 * rng.next(), 3.0 * rng.next(), 0.25 * rng.next()])
        .collect();
    // Outliers: two close pairs 15 m below and 40 m aside, and a few just outside the edges.
    for base in [[0.5, 0.5, -15.0], [40.0, -2.0, 0.1]] {
        pts.push(base);
        pts.push([base[0] + 0.05, base[1] - 0.04, base[2] + 0.03]);
    }
    for k in 0..6 {
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        let mut p = [0.3 * rng.next(), 0.3 * rng.next(), 0.0];
        p[k / 2] = s * (3.0 + 0.05 * (k as f64 + 1.0));
        pts.push(p);
    }
    let cell = 0.1;
    let grid = CellGrid::build_trimmed(pts.len(), |i| pts[i], cell, usize::MAX, 2e-3);
    // The outliers did not stretch the grid: cells keep their size and the box stays small.
    assert_eq!(grid.cell, cell);
    assert!(grid.dims[2] < 10, "grid z cells {}", grid.dims[2]);
    let mut checked = 0;
    for (i, p) in pts.iter().enumerate() {
        let mut found = Vec::new();
        grid.for_neighbours(*p, |j| found.push(j));
        for (j, q) in pts.iter().enumerate() {
            let d2: f64 = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum();
            if j != i && d2 < cell * cell {
                assert!(found.contains(&j), "point {i} misses neighbour {j}");
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "{checked} neighbour pairs checked");
}

/// The per-particle gather sums each particle's pairs in list order whatever the thread count:
/// the contact forces are bitwise the same on 1 and 3 threads, across list rebuilds and with
/// fast particles searched on their own (the result must not depend on the machine's cores).
#[test]
fn contact_forces_are_bitwise_independent_of_the_thread_count() {
    let run = |threads: usize| -> Vec<u32> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        pool.install(|| {
            let (l, mut body) = sheet([40, 30, 3]);
            let n = l.len();
            let mut rng = Lcg(99);
            let mut bonds = Vec::new();
            body.for_each_bond(|oi, i, j| bonds.push((oi, i, j)));
            for &(oi, i, _) in &bonds {
                if rng.next() < -0.2 {
                    body.break_bond(oi, i);
                }
            }
            let mut contact = IceContact::new(n);
            let params = ContactParams::default();
            let mut bits = Vec::new();
            let mut fast_steps = 0;
            let mut motion = MotionBound::new(n);
            let mut last = positions(&l, &body);
            for step in 0..12 {
                for k in 0..3 {
                    for i in 0..n {
                        body.u[k][i] += (0.02 * DX * rng.next()) as Real;
                    }
                }
                for i in (0..n).step_by(97) {
                    body.u[2][i] += (0.2 * DX * (step as f64).cos()) as Real;
                }
                if step == 6 {
                    // The whole sheet drifts by more than half the skin: a rebuild.
                    for i in 0..n {
                        body.u[1][i] += (0.3 * DX) as Real;
                    }
                }
                let pos = positions(&l, &body);
                motion.advance(&last, &pos);
                last = pos.clone();
                body.force.fill(0.0);
                contact.apply(&mut body, &pos, &params, Some(&motion), 1e-4);
                fast_steps += (contact.fast > 0) as usize;
                for k in 0..3 {
                    bits.extend(body.force[k].iter().map(|f| f.to_bits()));
                }
            }
            assert!(
                contact.pairs > 100,
                "{} pairs: the test must exercise contact",
                contact.pairs
            );
            assert!(
                contact.rebuilds >= 2,
                "{} rebuilds: the list must be rebuilt",
                contact.rebuilds
            );
            assert!(fast_steps > 3, "{fast_steps} steps with fast particles");
            bits
        })
    };
    let one = run(1);
    assert!(
        one == run(3),
        "contact forces differ between 1 and 3 threads"
    );
}

/// Parity of the two code paths of ice–ice contact: with the AVX-512 kernel evaluating the
/// contact of broken nearest-neighbour bonds (`PdBody::set_kernel_contact`) and the list
/// leaving those pairs out, the forces and the pairs in contact are those of the list alone.
#[test]
fn kernel_contact_of_broken_neighbours_matches_the_contact_list() {
    use icepd::bonds::{Kernel, KernelContact};
    if !Kernel::Avx512.is_available() {
        println!("no AVX-512 here: the kernel's contact is never on, nothing to compare");
        return;
    }
    let params = ContactParams::default();
    let build = |in_kernel: bool| {
        let (l, mut body) = sheet([24, 20, 3]);
        // No bond breaks during the evaluation (both paths see the same bonds).
        body.pmb.s0_tension = 1.0;
        body.pmb.s0_compression = 1.0;
        body.set_kernel(Kernel::Avx512);
        let range = icepd::contact::ice_ice_range(&params, DX, body.pmb.s0_compression);
        let k_sh = params.stiffness_factor * body.micro_modulus * DX * DX * DX;
        let on = body.set_kernel_contact(in_kernel.then_some(KernelContact { k_sh, range }));
        assert_eq!(on, in_kernel);
        let mut rng = Lcg(5);
        let mut bonds = Vec::new();
        body.for_each_bond(|oi, i, j| bonds.push((oi, i, j)));
        for &(oi, i, _) in &bonds {
            if rng.next() < 0.0 {
                body.break_bond(oi, i);
            }
        }
        // Jitter everywhere, and a block squeezed by 12% along x and y so that neighbours whose
        // bond broke overlap.
        for i in 0..l.len() {
            let [ix, iy, _] = l.coords(i);
            for k in 0..3 {
                body.u[k][i] = (0.01 * DX * rng.next()) as Real;
            }
            if (6..18).contains(&ix) && (5..15).contains(&iy) {
                body.u[0][i] -= (0.12 * DX * (ix as f64 - 6.0)) as Real;
                body.u[1][i] -= (0.12 * DX * (iy as f64 - 5.0)) as Real;
            }
        }
        let pos = positions(&l, &body);
        let mut contact = IceContact::new(l.len());
        body.compute_bond_forces();
        contact.apply(&mut body, &pos, &params, None, 1e-4);
        (body, contact.pairs)
    };
    let (list, list_pairs) = build(false);
    let (kernel, kernel_list_pairs) = build(true);
    let in_kernel = kernel.kernel_contact_pairs as usize;
    assert!(
        in_kernel > 100,
        "{in_kernel} pairs in the kernel: the test must exercise it"
    );
    assert_eq!(
        kernel_list_pairs + in_kernel,
        list_pairs,
        "pairs in contact"
    );
    let scale = (0..3)
        .flat_map(|k| list.force[k].iter())
        .fold(0.0f64, |m, f| m.max(f.abs() as f64));
    for k in 0..3 {
        for (i, (a, b)) in list.force[k].iter().zip(kernel.force[k].iter()).enumerate() {
            let d = (*a as f64 - *b as f64).abs();
            assert!(
                d <= 2e-6 * scale,
                "particle {i}, axis {k}: {a} against {b} ({scale})"
            );
        }
    }
}
