#!/usr/bin/env python3
"""Writes the mechanism-map sweep files of docs/reproduction.md, part 3:
examples/paper/mechanism_fig3.yaml, mechanism_fig7.yaml, mechanism_onset.yaml and
mechanism_arrest.yaml.

    python3 docs/reproduction/make_mechanism_sweeps.py     # from the repository root
"""
import os

# name, bond_reference, max_bonds_per_node, decision_interval, neighbour_interval, adhesive
VARIANTS = [
    ("every substrate node binds", "paper", 0, 1, 1, "all"),  # slowest first: workers end together
    ("paper", "paper", 0, 1, 1, "top"),
    ("tether", "tether", 0, 1, 1, "top"),
    ("one bond per node", "paper", 1, 1, 1, "top"),
    ("tether, one bond per node", "tether", 1, 1, 1, "top"),
    ("decisions every 4000 steps", "paper", 0, 4000, 1, "top"),
    ("pair list every 4000 steps", "paper", 0, 1, 4000, "top"),
]

SWEEPS = {
    "fig3": ("the paper's Fig. 3 points: E 0.061, k_off 7.6 gamma_dot_0, shear 0.1 / 0.19 / 0.6\n"
             "# gamma_dot_0 (the paper: stationary, saltation, rolling)", 3,
             [(0.1, 0.061, 7.6), (0.19, 0.061, 7.6), (0.6, 0.061, 7.6)]),
    "fig7": ("the paper's Fig. 7 points: E 0.073, shear 0.16 gamma_dot_0, k_off 1.5 / 4.0 / 7.6\n"
             "# gamma_dot_0 (the ends and the middle of the figure)", 3,
             [(0.16, 0.073, k) for k in (1.5, 4.0, 7.6)]),
    "onset": ("the onset scan: the Fig. 3 curve-1 point (shear 0.1 gamma_dot_0, E 0.061) at\n"
              "# k_off 0.5 / 0.05 / 0.005 gamma_dot_0 (k_off/gamma_dot 5 / 0.5 / 0.05)", 1,
             [(0.1, 0.061, k) for k in (0.5, 0.05, 0.005)]),
    "arrest": ("bonds that never break: the Fig. 3 curve-1 point (shear 0.1 gamma_dot_0, E 0.061)\n"
               "# with k_off 0, for 1e7 paper steps (5 times the paper's run), one seed", 1,
               [(0.1, 0.061, 0.0)]),
}

HEAD = """# The mechanism map, {what}.
# Each point for each model choice the paper leaves open (docs/modules/adhesion_bell.md) and for
# binding to every substrate node: the paper as written; tether (bonds born unstressed); one
# bond per node; both; Bell decisions every 4000 paper steps; the candidate-pair list renewed
# every 4000 paper steps (frozen in between); every substrate node adhesive.
# {seeds}, the demo box at s = 400 (rates x 400, step counts / 400),
# the substrate damped (0.1) as in the Fig. 6 and 9 maps. Results: docs/reproduction.md, part 3.
#   capsim sweep examples/paper/mechanism_{name}.yaml
# Written by python3 docs/reproduction/make_mechanism_sweeps.py
scene: demo.yaml
out: out/mechanism_{name}
workers: 2
replicas: {replicas}
set: ["study.time_compression=400", "bodies.substrate.damping=0.1", "output.plots=false"]
list:
"""

ITEM = ("  - {{study.shear_rate: {0:g}, study.E: {1:g}, study.k_off: {2:g},"
        " adhesion.bonds.bond_reference: {4},\n"
        "     adhesion.bonds.max_bonds_per_node: {5}, adhesion.bonds.decision_interval: {6},\n"
        "     adhesion.bonds.neighbour_interval: {7}, bodies.substrate.adhesive: {8}}}   # {3}\n")

TAIL = """observables: [study.mean_velocity_gamma0_R, study.slip_ratio, bonds.bonds, bonds.bonded_capsule_nodes,
              bonds.mean_stretch_rear, bonds.mean_stretch_front, bonds.tension_moment_y,
              bonds.contact_radius_rms, capsule.com_z, substrate.uz_min]
"""


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    for name, (what, replicas, points) in SWEEPS.items():
        seeds = "Three seeds per point" if replicas == 3 else "One seed per point"
        text = HEAD.format(what=what, seeds=seeds, name=name, replicas=replicas)
        if name == "arrest":  # 25,000 steps at s = 400
            text = text.replace('"output.plots=false"]', '"output.plots=false",\n      "run.steps=10000000"]')
        for v in VARIANTS:
            for p in points:
                text += ITEM.format(*p, *v)
        text += TAIL
        path = os.path.join(root, "examples", "paper", "mechanism_%s.yaml" % name)
        with open(path, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
