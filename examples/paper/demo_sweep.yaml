# The README's demo: examples/paper/demo.yaml (the paper's capsule and controls in a smaller
# box, time compressed 100 times) at the paper's Fig. 3 shear rates 0.1 and 0.6 gamma_dot_0
# (stationary and rolling in the paper; here both roll, at about gamma_dot R: docs/reproduction.md),
# two runs at a time. Each run writes its figures (runs/<id>/figures/); the sweep writes
# summary.csv (regime, mean velocity in gamma_dot_0 R) and plots/.
#   capsim sweep examples/paper/demo_sweep.yaml --plot
scene: demo.yaml
out: out/demo
workers: 2
replicas: 1
grid:
  study.shear_rate: [0.1, 0.6]
observables: [study.mean_velocity_gamma0_R, bonds.bonds, capsule.com_z]
