#!/usr/bin/env python3
"""Writes a LAMMPS `pair_style peri/pmb` input for the set-up of an icepd run, for a code-to-code
cross-check (scripts/lammps-crosscheck.sh). Plain Python 3.11, no packages.

    scripts/lammps_from_icepd.py RUN_DIR --out DIR [--hull-band-m 6]

RUN_DIR is an icepd run written with `run.vtk = true`: its scenario.resolved.toml gives the
sheet, the material, the water and the structure's speed; summary.json the time step; and
vtk/structure_000000.vtu the structure's surface particles at t = 0. The sheet is laid out at
icepd's lattice places (origin (0, -ny dx/2, -draft), cell centres), its fixed edges as icepd's.

Only the physics both codes have is allowed (checked, else exit 2): PMB bonds without surface
correction or partial volumes, Eq. 9 buoyancy, Eq. 10 contact, no friction, crushing cap, drag
or damping, bonds failing in tension only (icepd's s0c set to its largest value, 0.1).

What has to be matched, and how (LAMMPS' pair_peri_pmb.cpp):
- Short-range force: between any two particles closer than d = min(0.9 |xi0|, 1.35 lc), force
  density 15 c V_j (d - r)/delta, lc the `lattice` spacing. With lc = dx/1.35 the range is dx
  and the stiffness 15c/delta over it: Eq. 10 with r_sh = dx/2 and c_sh = 15c/m (m = delta/dx;
  4.975c for 3.015), which the icepd scenario must use (`contact.stiffness_factor`, checked).
  Nearest neighbours whose bond broke are repelled from 0.9 dx, as by icepd's ice-ice contact
  with s0c = 0.1 (range dx (1 - s0c)); other broken or never-bonded pairs from dx in LAMMPS,
  0.9 dx in icepd.
- The pair force uses V_j for both ends, so the structure's particles carry the ice's volume
  dx^3 and their stiffness is scaled instead, kspring(ice, hull) = c s^2/dx^2 for particles at
  spacing s: a wall of volume dx per unit area as icepd's, along the pair directions as Eq. 10
  (icepd's exact-surface wall is the continuum limit of the same sheet with the force along
  the normal; the two agree to leading order in the overlap, docs/validation.md).
- Partial volumes: LAMMPS weighs bonds within lc/2 of the horizon by (delta + lc/2 - r)/lc
  (with lc = dx/1.35 and m = 3.015: the |d|^2 = 8 and 9 shells by 0.752 and 0.520); icepd's run
  has none. c is raised by sum(|xi|)/sum(w |xi|) over the stencil so that the bulk stiffness
  under uniform strain, and so E, is the same; the same factor stiffens LAMMPS' ice-ice
  contact (left as is).
- The structure is set 1 m further back for LAMMPS' bond search at set-up (no ice-structure
  bonds), then moved into place; `fix move` carries it at icepd's speed.
"""
import argparse
import base64
import json
import math
import os
import struct
import sys
import tomllib

KNOT = 1852.0 / 3600.0


def die(msg):
    print(f"lammps_from_icepd: {msg}", file=sys.stderr)
    sys.exit(2)


def vtu_points(path):
    text = open(path).read()
    key = 'Name="Points"'
    at = text.index(key)
    start = text.index(">", at) + 1
    end = text.index("<", start)
    raw = base64.b64decode(text[start:end].strip())
    n = struct.unpack("<Q", raw[:8])[0]
    vals = struct.unpack(f"<{n // 4}f", raw[8 : 8 + n])
    return [vals[k : k + 3] for k in range(0, len(vals), 3)]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir")
    p.add_argument("--out", required=True)
    p.add_argument("--hull-band-m", type=float, default=6.0,
                   help="keep structure particles within this height of the sheet (m)")
    a = p.parse_args()

    sc = tomllib.load(open(os.path.join(a.run_dir, "scenario.resolved.toml"), "rb"))
    summary = json.load(open(os.path.join(a.run_dir, "summary.json")))
    ice, water, contact, st, run = sc["ice"], sc["water"], sc["contact"], sc["structure"], sc["run"]

    def need(cond, what):
        if not cond:
            die(f"{what}, for LAMMPS' peri/pmb to run the same physics; set it in the icepd scenario")

    need(ice["surface_correction"] == "off", "ice.surface_correction must be \"off\"")
    need(ice["partial_volume"] == "off", "ice.partial_volume must be \"off\"")
    need(water.get("buoyancy", "eq9") == "eq9", "water.buoyancy must be eq9")
    need(water["damping_per_s"] == 0 and water["drag_coefficient"] == 0, "water damping and drag must be 0")
    need(contact["friction"] == 0 and contact["crushing_pressure_pa"] == 0, "contact.friction and crushing_pressure_pa must be 0")
    need(contact["radius_factor"] == 0.5, "contact.radius_factor must be 0.5")
    need(contact["ice_ice"], "contact.ice_ice must be true")
    need(contact["structure_model"] == "surface", "contact.structure_model must be \"surface\"")
    need(contact.get("exit_speed_m_s", 1.0) >= 1e3, "contact.exit_speed_m_s must be >= 1e3 (no rebound limit)")
    need(ice["critical_stretch_compression"] >= 0.1, "ice.critical_stretch_compression must be 0.1 (bonds fail in tension only)")
    m = ice["horizon_ratio"]
    need(abs(contact["stiffness_factor"] - 15.0 / m) < 1e-9, f"contact.stiffness_factor must be 15/horizon_ratio = {15.0 / m!r}")
    need(os.path.exists(os.path.join(a.run_dir, "vtk", "structure_000000.vtu")), "the run needs run.vtk = true")

    h, layers = ice["thickness_m"], ice["layers"]
    dx = h / layers
    nx, ny, nz = round(ice["length_m"] / dx), round(ice["width_m"] / dx), layers
    e_mod, rho_i = ice["youngs_modulus_pa"], ice["density_kg_m3"]
    rho_w, g = water["density"], water["gravity"]
    s0t = ice["critical_stretch_tension"]
    delta = m * dx
    c = 12.0 * e_mod / (math.pi * delta**4)  # 3D PMB, nu = 1/4
    draft = h * rho_i / rho_w
    b = ice["boundary_layers"]
    edges = set(ice["fixed_edges"])
    speed = st["speed_kn"] * KNOT if "speed_kn" in st else st["speed_m_per_s"]
    spacing = st.get("particle_spacing_m", 0.5 * dx)
    dt = summary["dt_s"]
    steps = summary["steps"]
    load_every = run["load_every"]

    lc = dx / 1.35
    half = 0.5 * lc
    s_full = s_lmp = 0.0
    reach = int(math.floor(m)) + 1
    for i in range(-reach, reach + 1):
        for j in range(-reach, reach + 1):
            for k in range(-reach, reach + 1):
                r = dx * math.sqrt(i * i + j * j + k * k)
                if r == 0.0 or r > delta:
                    continue
                w = (delta + half - r) / lc if abs(r - delta) <= half else 1.0
                s_full += r
                s_lmp += w * r
    c_ice = c * s_full / s_lmp
    c_hull = c * spacing**2 / dx**2

    atoms = []
    for iz in range(nz):
        for iy in range(ny):
            for ix in range(nx):
                fixed = (("x-" in edges and ix < b) or ("x+" in edges and ix >= nx - b)
                         or ("y-" in edges and iy < b) or ("y+" in edges and iy >= ny - b))
                atoms.append((2 if fixed else 1, (ix + 0.5) * dx,
                              -0.5 * ny * dx + (iy + 0.5) * dx, -draft + (iz + 0.5) * dx))
    n_ice = len(atoms)
    z_lo, z_hi = -draft - a.hull_band_m, -draft + h + a.hull_band_m
    hull = [q for q in vtu_points(os.path.join(a.run_dir, "vtk", "structure_000000.vtu"))
            if z_lo <= q[2] <= z_hi]
    for x, y, z in hull:
        atoms.append((3, x - 1.0, y, z))

    os.makedirs(a.out, exist_ok=True)
    vol = dx**3
    lo = [min(at[d + 1] for at in atoms) - 1.0 for d in range(3)]
    hi = [max(at[d + 1] for at in atoms) + 1.0 for d in range(3)]
    with open(os.path.join(a.out, "icepd.data"), "w") as f:
        f.write(f"from icepd run {os.path.abspath(a.run_dir)}\n\n")
        f.write(f"{len(atoms)} atoms\n3 atom types\n\n")
        for d, name in enumerate("xyz"):
            f.write(f"{lo[d]:.6f} {hi[d]:.6f} {name}lo {name}hi\n")
        f.write("\nAtoms # peri\n\n")
        for n, (t, x, y, z) in enumerate(atoms, 1):
            f.write(f"{n} {t} {vol:.10e} {rho_i} {x:.10f} {y:.10f} {z:.10f}\n")

    with open(os.path.join(a.out, "icepd.in"), "w") as f:
        f.write(f"""# generated by scripts/lammps_from_icepd.py; types: 1 ice, 2 fixed ice, 3 structure
units           si
boundary        s s s
atom_style      peri
atom_modify     map array
lattice         sc {lc:.12g}
read_data       icepd.data
pair_style      peri/pmb
pair_coeff      1*2 1*2 {c_ice:.10e} {delta:.10g} {s0t} 0.0
pair_coeff      1*2 3 {c_hull:.10e} {delta:.10g} 1.0 0.0
pair_coeff      3 3 {c:.10e} {delta:.10g} 1.0 0.0
neigh_modify    exclude type 3 3
neighbor        {0.4 * dx:.6g} bin
group           ice type 1 2
group           mobile type 1
group           hull type 3
velocity        all set 0.0 0.0 0.0 sum no units box
timestep        {dt:.12g}
run             0
displace_atoms  hull move 1.0 0.0 0.0 units box
variable        frac atom "(z < {0.5 * dx})*(z > {-0.5 * dx})*({0.5 * dx} - z)/{dx} + (z <= {-0.5 * dx})"
variable        fz atom "{g}*({rho_w}*v_frac - {rho_i})"
fix             water mobile addforce 0.0 0.0 v_fz
fix             nve mobile nve
fix             move hull move linear {speed:.12g} 0.0 0.0 units box
compute         f hull reduce sum fx fy fz
variable        t equal step*dt
variable        fx equal c_f[1]*{vol:.10e}
variable        fy equal c_f[2]*{vol:.10e}
variable        fzl equal c_f[3]*{vol:.10e}
compute         dmg ice damage/atom
compute         damage ice reduce sum c_dmg
# icepd's ice_load.csv rows are means over the steps since the row before: the same here.
fix             mean all ave/time 1 {load_every} {load_every} v_fx v_fy v_fzl
variable        fxm equal f_mean[1]
variable        fym equal f_mean[2]
variable        fzm equal f_mean[3]
fix             load all print {load_every} "${{t}},${{fxm}},${{fym}},${{fzm}}" file ice_load.csv screen no title "t_s,fx_n,fy_n,fz_n"
thermo          {max(1, steps // 20)}
thermo_style    custom step v_t v_fx v_fzl c_damage cpu
run             {steps}
""")
    print(f"{len(atoms)} atoms ({n_ice} ice, {len(hull)} structure particles within the band), "
          f"c = {c:.6e}, c_ice = {c_ice:.6e} (x{s_full / s_lmp:.4f}), c_hull = {c_hull:.6e} "
          f"(spacing {spacing:g} m), lc = {lc:.6f}, dt = {dt:g} s, {steps} steps, speed {speed:.6g} m/s")


if __name__ == "__main__":
    main()
