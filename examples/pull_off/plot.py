#!/usr/bin/python3
"""Plot the pull-off comparison: load, bond count and capsule height against time.

usage: /usr/bin/python3 examples/pull_off/plot.py OUT_DIR   (writes OUT_DIR/pull_off.png)
Reads OUT_DIR/<run>/timeseries.csv for every run folder (e.g. bell/ and morse/).
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    cols = {n: [float(r[i]) for r in rows[1:]] for i, n in enumerate(names)}
    return cols


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out/pull_off"
    runs = sorted(d for d in os.listdir(out) if os.path.isfile(os.path.join(out, d, "timeseries.csv")))
    fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    for run in runs:
        c = read(os.path.join(out, run, "timeseries.csv"))
        t = c["step"]
        ax[0].plot(t, c["pull.load"], label=run)
        contacts = c.get("glue.bonds") or c.get("glue.pairs_in_range")
        label = "bonds" if "glue.bonds" in c else "pairs in range"
        ax[1].plot(t, contacts, label=f"{run}: {label}")
        ax[2].plot(t, c["capsule.com_z"], label=run)
    ax[0].set_ylabel("load on capsule [m dx/dt^2]")
    ax[1].set_ylabel("bonds / contacts")
    ax[2].set_ylabel("capsule centre z [dx]")
    ax[2].set_xlabel("step [dt]")
    for a in ax:
        a.legend()
        a.grid(alpha=0.3)
    fig.suptitle("Pull-off: Bell bonds vs Morse adhesion (same capsule, substrate, load)")
    fig.tight_layout()
    png = os.path.join(out, "pull_off.png")
    fig.savefig(png, dpi=110)
    print(png)


if __name__ == "__main__":
    main()
