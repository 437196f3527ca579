#!/usr/bin/env python3
"""Collects the force-velocity sweeps into docs/reproduction/force_velocity.csv: for every run
the load, the bond model, and the capsule's mean velocity along the load in the first and the
second half of the loaded part of the run (least-squares slopes of com_x; a threshold shows as
a second-half velocity falling towards zero while the load stays on), with the slip ratio and
the bonds at the end. Velocities at s = 1 (raw / s) in dx/dt and in gamma_dot_0 R.

    capsim sweep examples/paper/force_velocity.yaml           # with fluid, s = 400
    capsim sweep examples/paper/force_velocity_no_fluid.yaml  # without fluid, raw s = 400
    python3 docs/reproduction/collect_force_velocity.py out/force_velocity \
        out/force_velocity_no_fluid
"""
import csv
import os
import sys

S = 400.0                     # the compression of both sweeps
GAMMA0_R = 2.2222222222e-6 * 12.5  # gamma_dot_0 R at s = 1 [dx/dt]
LOAD_ON = 375 + 25            # steps (s = 400): load start + ramp


def series(path):
    rows = list(csv.reader(l for l in open(path) if not l.startswith("#")))
    names = [h.split(" [")[0] for h in rows[0]]
    return {n: [float(r[i]) for r in rows[1:]] for i, n in enumerate(names)}


def slope(t, x):
    n = len(t)
    mt, mx = sum(t) / n, sum(x) / n
    return sum((a - mt) * (b - mx) for a, b in zip(t, x)) / sum((a - mt) ** 2 for a in t)


def main(folders):
    out = []
    for folder in folders:
        fluid = "no_fluid" not in folder
        for r in csv.DictReader(open(os.path.join(folder, "sweep.csv"))):
            if r["status"] != "completed":
                continue
            d = series(os.path.join(folder, "runs", r["id"], "timeseries.csv"))
            f_raw = float(r["bodies.capsule.load_force"].strip("[]").split(",")[0])
            f1 = f_raw if fluid else f_raw / S  # the fluid sweep gives the load at s = 1
            t, x = d["step"], d["capsule.com_x"]
            end = t[-1]
            mid = LOAD_ON + (end - LOAD_ON) / 2
            a = [i for i, s in enumerate(t) if LOAD_ON <= s <= mid]
            b = [i for i, s in enumerate(t) if s >= mid]
            v1 = slope([t[i] for i in a], [x[i] for i in a]) / S
            v2 = slope([t[i] for i in b], [x[i] for i in b]) / S
            om = [d["capsule.omega_y"][i] * d["capsule.r_mean"][i] for i in b]
            vx = [d["capsule.vcom_x"][i] for i in b]
            slip = (sum(om) / len(om)) / (sum(vx) / len(vx)) if sum(vx) != 0 else float("nan")
            out.append({"fluid": "yes" if fluid else "no",
                        "bond_reference": r["adhesion.bonds.bond_reference"],
                        "load_s1": "%.4g" % f1,
                        "v_first_half": "%.4g" % v1, "v_second_half": "%.4g" % v2,
                        "v_first_half_gamma0_R": "%.4g" % (v1 / GAMMA0_R),
                        "v_second_half_gamma0_R": "%.4g" % (v2 / GAMMA0_R),
                        "slip_ratio": "%.3g" % slip, "bonds": "%d" % d["bonds.bonds"][-1],
                        "com_z": "%.3f" % d["capsule.com_z"][-1],
                        "displacement_dx": "%.3f" % (x[-1] - x[0])})
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "force_velocity.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(out[0].keys()))
        w.writeheader()
        w.writerows(out)
    print("wrote", path, len(out), "rows")


if __name__ == "__main__":
    main(sys.argv[1:])
