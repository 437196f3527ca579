# Our reduced Fig. 3 (docs/reproduction.md): the demo box (examples/paper/demo.yaml, s = 100)
# at the paper's Fig. 3 point (E 0.061, Phi 0.62, k_off 7.6 gamma_dot_0) for its three shear
# rates: stationary, saltation and rolling in the paper. One run each, about 2 minutes of one
# core per run.
#   capsim sweep examples/paper/demo_fig3.yaml --plot
scene: demo.yaml
out: out/demo_fig3
workers: 1
replicas: 1
set: ["study.E=0.061", "study.k_off=7.6"]
grid:
  study.shear_rate: [0.1, 0.19, 0.6]
observables: [study.mean_velocity_gamma0_R, bonds.bonds, capsule.com_z]
