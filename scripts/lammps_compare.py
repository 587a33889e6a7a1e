#!/usr/bin/env python3
"""Compares two load histories (icepd's and LAMMPS' ice_load.csv: t_s, fx_n, fy_n, fz_n, the
force of the ice on the structure; resistance = -fx): means after first contact, maxima and
window means (0.1 s, or 1 s for records over 2 s), as a Markdown table; with a third argument also an SVG of both
resistance histories. Plain Python.

    scripts/lammps_compare.py ICEPD_CSV LAMMPS_CSV [PLOT.svg]
"""
import csv
import sys


def read(path):
    with open(path) as f:
        return [(float(r["t_s"]), -float(r["fx_n"]), float(r["fz_n"])) for r in csv.DictReader(f)]


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def stats(h, first):
    after = [(t, fx, fz) for t, fx, fz in h if t >= first]
    out = {
        "first contact (s)": next(t for t, fx, _ in h if fx != 0.0),
        "mean resistance from first contact (kN)": mean([fx for _, fx, _ in after]) / 1e3,
        "max resistance (kN)": max(fx for _, fx, _ in after) / 1e3,
        "mean vertical (kN)": mean([fz for _, _, fz in after]) / 1e3,
    }
    t_end = h[-1][0]
    step = 0.1 if t_end - first < 2.0 else 1.0
    lo = first
    while lo < t_end - 1e-9:
        hi = min(lo + step, t_end)
        out[f"mean resistance {lo:.2f}–{hi:.2f} s (kN)"] = mean([fx for t, fx, _ in h if lo <= t < hi]) / 1e3
        lo = hi
    return out


def svg(path, series, t_max, f_max):
    w, h, m = 720, 360, 50
    sx = lambda t: m + (w - 2 * m) * t / t_max
    sy = lambda f: h - m - (h - 2 * m) * f / f_max
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<line x1="{m}" y1="{h-m}" x2="{w-m}" y2="{h-m}" stroke="black"/>',
           f'<line x1="{m}" y1="{m}" x2="{m}" y2="{h-m}" stroke="black"/>',
           f'<text x="{w/2}" y="{h-12}" text-anchor="middle">time (s)</text>',
           f'<text x="14" y="{h/2}" transform="rotate(-90 14 {h/2})" text-anchor="middle">resistance (kN)</text>']
    for k in range(6):
        t, f = t_max * k / 5, f_max * k / 5
        out.append(f'<text x="{sx(t):.1f}" y="{h-m+16}" text-anchor="middle">{t:.2f}</text>')
        out.append(f'<text x="{m-6}" y="{sy(f)+4:.1f}" text-anchor="end">{f/1e3:.0f}</text>')
    for n, (name, colour, hist) in enumerate(series):
        pts = " ".join(f"{sx(t):.1f},{sy(max(fx, 0.0)):.1f}" for t, fx, _ in hist)
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.2" points="{pts}"/>')
        out.append(f'<text x="{m+10}" y="{m+16*(n+1)}" fill="{colour}">{name}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


a, b = read(sys.argv[1]), read(sys.argv[2])
first = min(next(t for t, fx, _ in h if fx != 0.0) for h in (a, b))
sa, sb = stats(a, first), stats(b, first)
print("| quantity | icepd | LAMMPS | icepd / LAMMPS |")
print("|---|---|---|---|")
for k in sa:
    x, y = sa[k], sb.get(k, float("nan"))
    r = x / y if y else float("nan")
    print(f"| {k} | {x:.4g} | {y:.4g} | {r:.3f} |")
if len(sys.argv) > 3:
    t_max = max(a[-1][0], b[-1][0])
    f_max = max(fx for h in (a, b) for _, fx, _ in h) * 1.05
    svg(sys.argv[3], [("icepd", "#1f77b4", a), ("LAMMPS peri/pmb", "#d62728", b)], t_max, f_max)
