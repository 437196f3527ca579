# A capsule settling onto a substrate under the user-defined `soft_glue` (solids only).
run: {steps: 3000, seed: 1, threads: 1}
output: {dir: out/user_adhesion, timeseries_interval: 100}
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 12, 9.5], radius: 6.0, subdivisions: 2,
     k: 1.0e-3, damping: 0.005}
  - {name: substrate, model: lsm_substrate, nx: 24, ny: 24, nz: 4, k: 2.0e-4, damping: 0.005}
adhesion:
  - {model: soft_glue, between: [capsule, substrate], eps: 1.0e-6, r_m: 1.0, r_c: 2.0}
