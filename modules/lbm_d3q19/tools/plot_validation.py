#!/usr/bin/python3
"""Plot error against wall time for the lbm_d3q19 validation cases.

Usage (Debian python with matplotlib; the pyenv `python3` on PATH has none):
    build-lbm/modules/lbm_d3q19/capsim_lbm_validation > build-lbm/fluid_validation.csv
    /usr/bin/python3 modules/lbm_d3q19/tools/plot_validation.py \
        build-lbm/fluid_validation.csv docs/validation/fluid_error_vs_time.png
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src, dst):
    runs = defaultdict(list)
    with open(src, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["case"], float(row["tau"]))
            runs[key].append((int(row["resolution"]), float(row["seconds"]), float(row["error"])))
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    markers = {"couette": "s", "poiseuille": "o", "shear_wave": "^", "couette_startup": "D"}
    for (case, tau), pts in sorted(runs.items()):
        pts.sort()
        t = [max(p[1], 1e-6) for p in pts]
        e = [max(p[2], 1e-17) for p in pts]
        ax.loglog(t, e, marker=markers.get(case, "x"), label=f"{case}, tau={tau:g}")
        ax.annotate(str(pts[-1][0]), (t[-1], e[-1]), fontsize=7, xytext=(3, 0),
                    textcoords="offset points")
    ax.set_xlabel("wall time of the run [s] (1 thread, shared machine)")
    ax.set_ylabel("relative error")
    ax.set_title("lbm_d3q19 validation: error vs run time (label: finest N)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(dst, dpi=120)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
