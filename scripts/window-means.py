#!/usr/bin/env python3
"""Means of the resistance (-fx_n, kN) of an icepd ice_load.csv over consecutive windows.

    scripts/window-means.py DIR/ice_load.csv [WINDOW_S] [COLUMN]

WINDOW_S defaults to 2 s, COLUMN to fx_n (printed negated, as the resistance; fz_n and fy_n
are printed as they are). A window (a, a + WINDOW_S] takes the rows whose t_s falls in it; the last one takes
the rest.
The docs' "2 s means" are this script's output.
"""
import csv
import math
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    path = sys.argv[1]
    window = float(sys.argv[2]) if len(sys.argv) > 2 else 2.0
    column = sys.argv[3] if len(sys.argv) > 3 else "fx_n"
    if not window > 0:
        sys.exit(f"WINDOW_S must be > 0, got {window}")
    sign = -1.0 if column == "fx_n" else 1.0
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or column not in rows[0]:
        sys.exit(f"{path}: no column {column!r}")
    t = [float(r["t_s"]) for r in rows]
    v = [sign * float(r[column]) for r in rows]
    # A last window shorter than 1% of WINDOW_S (the run's final row a step past the end)
    # joins the one before.
    n = max(1, math.ceil(max(t) / window - 0.01))
    out = []
    for k in range(n):
        a, b = k * window, (k + 1) * window if k + 1 < n else math.inf
        w = [x for ti, x in zip(t, v) if a < ti <= b]
        out.append(sum(w) / len(w) / 1e3 if w else float("nan"))
    print(" / ".join(f"{x:.1f}" for x in out))


if __name__ == "__main__":
    main()
