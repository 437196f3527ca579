# Our reduced Fig. 9 (docs/reproduction.md): phase map in (k_off, shear rate) at Phi 0.62 and
# E 0.073 on the demo box (examples/paper/demo.yaml), compressed 400 times with the substrate
# damped (0.1 m/dt), as demo_fig6.yaml. One run per point (the paper: three), about 40 s of
# one core per run.
#   capsim sweep examples/paper/demo_fig9.yaml --plot
scene: demo.yaml
out: out/demo_fig9
workers: 2
replicas: 1
set: ["study.E=0.073", "study.time_compression=400", "bodies.substrate.damping=0.1"]
grid:
  study.k_off: [1.5, 2.7, 4.0, 7.6]
  study.shear_rate: [0.1, 0.16, 0.3]
observables: [study.mean_velocity_gamma0_R, bonds.bonds, capsule.com_z]
