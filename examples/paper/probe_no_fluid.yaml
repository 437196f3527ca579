# The load-controlled probe without fluid: the demo's capsule and substrate at the Fig. 3
# curve-1 point (E 0.061, Phi 0.62, k_off 7.6 gamma_dot_0, k_on 1e-3) with no fluid, compressed
# 400 times by hand (a study needs a fluid, so the raw values are written out: the capsule's,
# the substrate's and the bonds' stiffness and both rates x 400, step counts / 400; they are the
# values `capsim run examples/paper/demo.yaml --set study.E=0.061 --set
# study.time_compression=400` writes to its scene.yaml). In place of the fluid's drag every
# capsule node has a velocity damping of 0.05 m/dt: 1926 x 0.05 = 96 m/dt, about the drag
# 6 pi mu R x 2 of this sphere beside a wall. The load (x 400: 0.086 = 2.15e-4 at s = 1, the
# shear flow's force at 0.1 gamma_dot_0, examples/paper/force_velocity.yaml) starts at step 375
# (the paper's 1.5e5) over 25 steps (1e4). 10,000 steps = 4e6 paper steps.
#   capsim run examples/paper/probe_no_fluid.yaml --out out/probe
#   capsim sweep examples/paper/force_velocity_no_fluid.yaml
run: {steps: 10000, seed: 1, threads: 1, check_interval: 1000}
output: {timeseries_interval: 13, snapshot_interval: 0, plots: false}
bodies:
  - name: capsule
    model: lsm_shell
    center: [25, 16, 22.0]
    radius: 12.5
    layers: 3
    layer_spacing: 1.5
    subdivisions: 3
    k: 0.032                    # 0.8e-4 x 400
    mass: 3.06
    damping: 0.05
    load_force: [0.086, 0, 0]
    load_start: 375
    load_ramp_steps: 25
  - name: substrate
    model: lsm_substrate
    nx: 52
    ny: 34
    nz: 9
    origin: [-0.5, -0.5, -0.5]
    k: 1.0033797949737862e-3    # E 0.061: 2.50845e-06 x 400
    damping: 0.1
adhesion:
  - {name: bonds, model: bell, between: [capsule, substrate],
     kappa: 1.19138860288752e-4,  # Phi 0.62: 2.97847e-07 x 400
     k_on: 0.4, k_off: 6.755555555555556e-3}   # 1e-3 and 7.6 x 2.2222e-6 (gamma_dot_0), x 400
