# Pull-off with Bell bonds (solids only). morse.yaml differs only in the adhesion model.
run: {steps: 12000, seed: 3, threads: 1}
units: {dx: 0.8e-6, viscosity: 1.0e-6, density: 1000, tau: 1.0}
output: {timeseries_interval: 50, snapshot_interval: 0}
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 12, 9.7], radius: 6.0, subdivisions: 2,
     layers: 3, layer_spacing: 1.5, k: 1.0e-3, damping: 0.003}
  - {name: substrate, model: lsm_substrate, nx: 24, ny: 24, nz: 4, k: 2.0e-4, damping: 0.003}
adhesion:
  - {name: glue, model: bell, between: [capsule, substrate], kappa: 2.0e-5, l_eq: 1.0,
     k_on: 1.0e-2, k_off: 1.0e-4, r0_kappa_over_kT: 0.9, kappa_over_kT: 2.1}
  - {name: pull, model: ramp_pull, between: [capsule, substrate], press_force: 1.0e-3,
     press_steps: 3000, ramp_rate: 2.0e-7}
