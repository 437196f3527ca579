# The small system the checkpoint fuzzer restores into (tools/fuzz.sh writes the seed
# checkpoint from this same scene with the fuzz build's driver).
run: {steps: 40, seed: 2, threads: 1}
output: {timeseries_interval: 0, checkpoint_final: true}
fluid: {model: lbm_d3q19, nx: 16, ny: 16, nz: 14, tau: 1.0, top_wall_velocity: 0.001}
bodies:
  - {name: capsule, model: lsm_shell, center: [8, 8, 7.5], radius: 4.0, subdivisions: 1,
     layers: 2, layer_spacing: 1.5, k: 1.0e-3, damping: 0.003}
  - {name: substrate, model: lsm_substrate, nx: 18, ny: 18, nz: 3, k: 2.0e-4}
adhesion:
  - {name: glue, model: morse, between: [capsule, substrate]}
