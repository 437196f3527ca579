#!/usr/bin/python3
"""Plot error vs wall time from capsim_solids_accuracy's CSV.

usage: /usr/bin/python3 modules/lsm_substrate/tools/plot_solids_accuracy.py CSV PNG
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = list(csv.DictReader(open(sys.argv[1])))
fig, axes = plt.subplots(1, 2, figsize=(10, 4))
for ax, case in zip(axes, ["shell", "substrate"]):
    for method, marker in [("rk4", "o"), ("verlet", "s")]:
        pts = [r for r in rows if r["case"] == case and r["method"] == method]
        pts.sort(key=lambda r: float(r["wall_s"]))
        x = [float(r["wall_s"]) for r in pts]
        y = [max(float(r["error"]), 1e-16) for r in pts]
        ax.loglog(x, y, marker=marker, linestyle="-", label=method)
        for r, xi, yi in zip(pts, x, y):
            ax.annotate(f"h={float(r['h']):g}", (xi, yi), fontsize=6, xytext=(3, 3),
                        textcoords="offset points")
    ax.set_title(f"{case}: error at t = 200 vs wall time")
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("max |x - x_ref| [dx]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
