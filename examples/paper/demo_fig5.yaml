# Our reduced Fig. 5 (docs/reproduction.md): mean velocity against E = E_sub/E_cap on the demo
# box (examples/paper/demo.yaml, s = 100) at the paper's shear 0.15 gamma_dot_0 and
# k_off 7.6 gamma_dot_0, the softer capsule (Phi 0.62), one run per point (the paper: 3-4).
#   capsim sweep examples/paper/demo_fig5.yaml --plot
scene: demo.yaml
out: out/demo_fig5
workers: 1
replicas: 1
set: ["study.shear_rate=0.15", "study.k_off=7.6"]
grid:
  study.E: [0.05, 0.061, 0.073, 0.1]
observables: [study.mean_velocity_gamma0_R, bonds.bonds, capsule.com_z]
