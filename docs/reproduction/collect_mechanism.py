#!/usr/bin/env python3
"""Collects the mechanism-map sweeps into docs/reproduction/mechanism.csv (one row per point
and model choice), the table that plot.py draws as mechanism_map.png.

    capsim sweep examples/paper/mechanism_fig3.yaml     # and _fig7, _onset
    python3 docs/reproduction/collect_mechanism.py out/mechanism_fig3 out/mechanism_fig7 \
        out/mechanism_onset

Reads each folder's summary.csv (capsim sweep writes it; `capsim sweep FILE --aggregate`
rewrites it from the run folders) and sweep.csv (per-run regimes and wall times).
"""
import csv
import os
import statistics
import sys

K = "adhesion.bonds."
COLUMNS = ["sweep", "variant", "shear_rate", "E", "k_off", "k_off_over_gamma_dot", "n",
           "regimes", "point_regime", "velocity_gamma_R", "velocity_gamma_R_sem",
           "creep_gamma_R", "creep_resolved", "slip_ratio", "bonds", "bonded_capsule_nodes",
           "stretch_rear", "stretch_front", "tension_moment_y", "contact_radius_rms",
           "com_z", "substrate_uz_min", "wall_s_median"]


OBSERVABLES = ["creep_gamma_R", "slip_ratio", "bonds", "bonded_capsule_nodes", "stretch_rear",
               "stretch_front", "tension_moment_y", "contact_radius_rms", "com_z",
               "substrate_uz_min"]


def variant(r):
    ref, nmax = r[K + "bond_reference"], int(r[K + "max_bonds_per_node"])
    dec, nl = int(r[K + "decision_interval"]), int(r[K + "neighbour_interval"])
    parts = []
    if r["bodies.substrate.adhesive"] == "all":
        parts.append("every substrate node binds")
    if ref == "tether":
        parts.append("tether")
    if nmax:
        parts.append("%d bond per node" % nmax if nmax == 1 else "%d bonds per node" % nmax)
    if dec > 1:
        parts.append("decisions every %d steps" % dec)
    if nl > 1:
        parts.append("pair list every %d steps" % nl)
    return ", ".join(parts) if parts else "paper"


POINT_KEYS = ["study.shear_rate", "study.E", "study.k_off", K + "bond_reference",
              K + "max_bonds_per_node", K + "decision_interval", K + "neighbour_interval",
              "bodies.substrate.adhesive"]


def main(folders):
    out = []
    for folder in folders:
        name = os.path.basename(os.path.normpath(folder)).replace("mechanism_", "")
        runs = list(csv.DictReader(open(os.path.join(folder, "sweep.csv"))))
        for p in csv.DictReader(open(os.path.join(folder, "summary.csv"))):
            mine = [r for r in runs if all(r[k] == p[k] for k in POINT_KEYS)]
            done = [r for r in mine if r["status"] == "completed"]
            shear = float(p["study.shear_rate"])
            v = p["study.mean_velocity_gamma0_R_mean"]
            vs = p["study.mean_velocity_gamma0_R_sem"]
            g = lambda c: p.get(c + "_mean", "")
            out.append({
                "sweep": name, "variant": variant(p), "shear_rate": p["study.shear_rate"],
                "E": p["study.E"], "k_off": p["study.k_off"],
                "k_off_over_gamma_dot": "%.4g" % (float(p["study.k_off"]) / shear),
                "n": p["n"], "regimes": " ".join(r["regime"] for r in done),
                "point_regime": p["regime"],
                "velocity_gamma_R": "%.4f" % (float(v) / shear) if v else "",
                "velocity_gamma_R_sem": "%.4f" % (float(vs) / shear) if vs not in ("", "nan") else "",
                "creep_gamma_R": p["creep_velocity_gamma_R_mean"],
                "creep_resolved": p["creep_resolved"],
                "slip_ratio": g("study.slip_ratio"), "bonds": g("bonds.bonds"),
                "bonded_capsule_nodes": g("bonds.bonded_capsule_nodes"),
                "stretch_rear": g("bonds.mean_stretch_rear"),
                "stretch_front": g("bonds.mean_stretch_front"),
                "tension_moment_y": g("bonds.tension_moment_y"),
                "contact_radius_rms": g("bonds.contact_radius_rms"),
                "com_z": g("capsule.com_z"), "substrate_uz_min": g("substrate.uz_min"),
                "wall_s_median": "%.1f" % statistics.median(float(r["wall_time_s"]) for r in done)
                if done else "",
            })
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "mechanism.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for row in out:
            for c in OBSERVABLES:  # 4 significant digits; empty stays empty
                if row[c] not in ("", "nan"):
                    row[c] = "%.4g" % float(row[c])
            w.writerow(row)
    print("wrote", path, len(out), "rows")


if __name__ == "__main__":
    main(sys.argv[1:])
