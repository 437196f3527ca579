# The load-controlled probe with fluid: the capsule of the Fig. 3 curve-1 point (E 0.061,
# k_off 7.6 gamma_dot_0) adhered to the substrate in fluid at rest (study.shear_rate 0), pulled
# along x by a prescribed force through its centre (bodies.capsule.load_force, at s = 1 in
# m dx/dt^2; x s under compression), switched on at the paper's flow start (1.5e5 steps) over
# 1e4 steps, for bonds as written (paper) and born unstressed (tether). F = 2.15e-4 is the
# force of the shear flow at 0.1 gamma_dot_0 on this capsule held at its height (Goldman, Cox
# & Brenner 1967: 1.70 x 6 pi mu R gamma_dot h, h = 14.5 dx). A threshold is a load F > 0 whose
# velocity falls towards zero as the run goes on (the creep fit and the two halves of the run:
# docs/reproduction.md, part 3). 4e6 paper steps at s = 400 (10,000 steps).
#   capsim sweep examples/paper/force_velocity.yaml
scene: demo.yaml
out: out/force_velocity
workers: 2
replicas: 1
set: ["study.time_compression=400", "study.shear_rate=0", "study.E=0.061", "study.k_off=7.6",
      "bodies.substrate.damping=0.1", "run.steps=4000000", "output.plots=false",
      "bodies.capsule.load_start=150000", "bodies.capsule.load_ramp_steps=10000"]
grid:
  adhesion.bonds.bond_reference: [paper, tether]
  bodies.capsule.load_force: [[0, 0, 0], [5.4e-5, 0, 0], [1.08e-4, 0, 0], [2.15e-4, 0, 0],
                              [4.3e-4, 0, 0], [8.6e-4, 0, 0]]
observables: [capsule.com_x, capsule.vcom_x, capsule.omega_y, study.slip_ratio, bonds.bonds,
              bonds.tension_moment_y, bonds.mean_stretch_rear, bonds.mean_stretch_front,
              bonds.contact_radius_rms, coupling.capsule.fx]
