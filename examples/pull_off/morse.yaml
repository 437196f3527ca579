# Pull-off with Morse adhesion (solids only). bell.yaml differs only in the adhesion model.
run: {steps: 12000, seed: 3, threads: 1}
units: {dx: 0.8e-6, viscosity: 1.0e-6, density: 1000, tau: 1.0}
output: {timeseries_interval: 50, snapshot_interval: 0}
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 12, 9.7], radius: 6.0, subdivisions: 2,
     layers: 3, layer_spacing: 1.5, k: 1.0e-3, damping: 0.003}
  - {name: substrate, model: lsm_substrate, nx: 24, ny: 24, nz: 4, k: 2.0e-4, damping: 0.003}
adhesion:
  - {name: glue, model: morse, between: [capsule, substrate], D: 2.5e-6, r0: 1.0, lambda: 0.5,
     r_cut: 2.0}
  - {name: pull, model: ramp_pull, between: [capsule, substrate], press_force: 1.0e-3,
     press_steps: 3000, ramp_rate: 2.0e-7}
