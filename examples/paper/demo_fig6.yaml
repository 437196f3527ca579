# Our reduced Fig. 6 (docs/reproduction.md): phase map in (E, shear rate) at Phi 0.62 and
# k_off 7.6 gamma_dot_0 on the demo box (examples/paper/demo.yaml), compressed 400 times
# (within 1.3 % of the s = 5 reference velocity at this damping, docs/validation.md) with the
# substrate damped (0.1 m/dt) so that the soft, low-rate points do not ring. One run per
# point (the paper: the regime of its runs), about 40 s of one core per run.
#   capsim sweep examples/paper/demo_fig6.yaml --plot
scene: demo.yaml
out: out/demo_fig6
workers: 2
replicas: 1
set: ["study.k_off=7.6", "study.time_compression=400", "bodies.substrate.damping=0.1"]
grid:
  study.E: [0.024, 0.05, 0.073, 0.121]
  study.shear_rate: [0.1, 0.15, 0.3, 0.6]
observables: [study.mean_velocity_gamma0_R, bonds.bonds, capsule.com_z]
