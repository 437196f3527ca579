# The mechanism map, the onset scan: the Fig. 3 curve-1 point (shear 0.1 gamma_dot_0, E 0.061) at
# k_off 0.5 / 0.05 / 0.005 gamma_dot_0 (k_off/gamma_dot 5 / 0.5 / 0.05).
# Each point for each model choice the paper leaves open (docs/modules/adhesion_bell.md) and for
# binding to every substrate node: the paper as written; tether (bonds born unstressed); one
# bond per node; both; Bell decisions every 4000 paper steps; the candidate-pair list renewed
# every 4000 paper steps (frozen in between); every substrate node adhesive.
# One seed per point, the demo box at s = 400 (rates x 400, step counts / 400),
# the substrate damped (0.1) as in the Fig. 6 and 9 maps. Results: docs/reproduction.md, part 3.
#   capsim sweep examples/paper/mechanism_onset.yaml
# Written by python3 docs/reproduction/make_mechanism_sweeps.py
scene: demo.yaml
out: out/mechanism_onset
workers: 2
replicas: 1
set: ["study.time_compression=400", "bodies.substrate.damping=0.1", "output.plots=false"]
list:
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.5, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: all}   # every substrate node binds
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.05, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: all}   # every substrate node binds
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.005, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: all}   # every substrate node binds
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.5, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # paper
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.05, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # paper
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.005, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # paper
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.5, adhesion.bonds.bond_reference: tether,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # tether
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.05, adhesion.bonds.bond_reference: tether,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # tether
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.005, adhesion.bonds.bond_reference: tether,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # tether
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.5, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 1, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # one bond per node
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.05, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 1, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # one bond per node
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.005, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 1, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # one bond per node
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.5, adhesion.bonds.bond_reference: tether,
     adhesion.bonds.max_bonds_per_node: 1, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # tether, one bond per node
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.05, adhesion.bonds.bond_reference: tether,
     adhesion.bonds.max_bonds_per_node: 1, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # tether, one bond per node
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.005, adhesion.bonds.bond_reference: tether,
     adhesion.bonds.max_bonds_per_node: 1, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # tether, one bond per node
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.5, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 4000,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # decisions every 4000 steps
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.05, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 4000,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # decisions every 4000 steps
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.005, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 4000,
     adhesion.bonds.neighbour_interval: 1, bodies.substrate.adhesive: top}   # decisions every 4000 steps
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.5, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 4000, bodies.substrate.adhesive: top}   # pair list every 4000 steps
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.05, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 4000, bodies.substrate.adhesive: top}   # pair list every 4000 steps
  - {study.shear_rate: 0.1, study.E: 0.061, study.k_off: 0.005, adhesion.bonds.bond_reference: paper,
     adhesion.bonds.max_bonds_per_node: 0, adhesion.bonds.decision_interval: 1,
     adhesion.bonds.neighbour_interval: 4000, bodies.substrate.adhesive: top}   # pair list every 4000 steps
observables: [study.mean_velocity_gamma0_R, study.slip_ratio, bonds.bonds, bonds.bonded_capsule_nodes,
              bonds.mean_stretch_rear, bonds.mean_stretch_front, bonds.tension_moment_y,
              bonds.contact_radius_rms, capsule.com_z, substrate.uz_min]
