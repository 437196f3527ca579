# Our reduced Fig. 7 (docs/reproduction.md): the demo box (examples/paper/demo.yaml, s = 100)
# at the paper's Fig. 7 point (shear 0.16 gamma_dot_0, E 0.073, Phi 0.62) for the paper's
# five off-rates, one run each (the paper: three). About 2.5 minutes of one core per run.
#   capsim sweep examples/paper/demo_fig7.yaml --plot
scene: demo.yaml
out: out/demo_fig7
workers: 1
replicas: 1
set: ["study.shear_rate=0.16"]
grid:
  study.k_off: [1.5, 2.7, 4.0, 5.5, 7.6]
observables: [study.mean_velocity_gamma0_R, bonds.bonds, capsule.com_z]
