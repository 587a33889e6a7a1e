#!/usr/bin/env python3
"""The running crack of an `icepd verify griffith --out DIR` record, row by row.

For each history row (every 20 steps) from the first advance of the crack to the end:
the crack half-length over a, the remote stress at the grips, the static energy release rate
G_s = pi x sigma^2 F(2x/W)^2 / E of a crack of the current half-length x at that stress (Tada's
F) over the lattice's G, Freund's equation of motion v/c_R = 1 - G/G_s with that G_s (a crude
estimate: the grips' stress, not the dynamic field at the tip), and the tip's speed over the
last two rows (40 steps) over c_R. Also the largest of those speeds before the edge, and the
bonds broken per metre of crack growth over those of the straight pre-cut (1 for a single
crack on its plane, more if it branched). And what the grips add while the crack crosses that
span: the remote strain at its start and end, and the gain of the stored elastic energy
(∝ strain²) over it.

    python3 scripts/griffith-freund.py docs/results/griffith/a4
"""
import csv, json, math, os, sys

d = sys.argv[1]
r = json.load(open(os.path.join(d, "griffith.json")))
a, w = r["crack_half_length_m"], r["width_m"]
e, g = r["config"]["youngs_modulus_pa"], r["lattice_fracture_energy_j_m2"]
cr = r["rayleigh_speed_m_s"]
hist = list(csv.DictReader(open(os.path.join(d, "griffith.csv"))))
rows = [(float(x["t_s"]), float(x["stress_pa"]), float(x["crack_half_length_m"]))
        for x in hist]
strain = [float(x["strain"]) for x in hist]
span = (a + 0.25 * (0.5 * w - a), a + 0.75 * (0.5 * w - a))
print("x_over_a,stress_mpa,gs_over_g,freund_v_over_cr,window_v_over_cr,in_speed_span")
fastest = 0.0
for k, (t, s, x) in enumerate(rows):
    if x <= a:
        continue
    lam = 2 * x / w
    f = (1 - 0.025 * lam**2 + 0.06 * lam**4) * math.sqrt(1 / math.cos(math.pi * lam / 2))
    gs = math.pi * x * s * s * f * f / e
    vf = max(0.0, 1 - g / gs)
    vw = (x - rows[k - 2][2]) / (t - rows[k - 2][0]) / cr if k >= 2 else float("nan")
    if x < 0.5 * w - r["config"]["m"] * r["config"]["dx"] and vw == vw:
        fastest = max(fastest, vw)
    print(f"{x / a:.3f},{s / 1e6:.4f},{gs / g:.2f},{vf:.2f},{vw:.2f},{int(span[0] <= x <= span[1])}")
print(f"# measured speed across the span {r['crack_speed_ratio']:.3f} c_R; "
      f"fastest 40-step window before the last horizon {fastest:.2f} c_R", file=sys.stderr)
grown = 2 * (rows[-1][2] - a)
per_m = float(hist[-1]["new_broken_bonds"]) / grown / (r["precrack_bonds"] / (2 * a))
print(f"# broken bonds per metre of growth over the pre-cut's: {per_m:.2f} "
      f"({hist[-1]['new_broken_bonds']} new)", file=sys.stderr)
inside = [k for k, (_, _, x) in enumerate(rows) if span[0] <= x <= span[1]]
if inside:
    e0, e1 = strain[inside[0]], strain[inside[-1]]
    t0, t1 = rows[inside[0]][0], rows[inside[-1]][0]
    print(f"# across the span ({1e3 * (t1 - t0):.3f} ms) the grips' strain goes "
          f"{e0:.4e} -> {e1:.4e} (+{100 * (e1 / e0 - 1):.1f}%, stored energy "
          f"+{100 * ((e1 / e0) ** 2 - 1):.1f}%)", file=sys.stderr)
