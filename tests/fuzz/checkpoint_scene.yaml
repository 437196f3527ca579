# The small system the checkpoint fuzzer restores into (tools/fuzz.sh writes the seed
# checkpoint from this same scene with the fuzz build's driver).
run: {steps: 40, seed: 2, threads: 1}
output: {timeseries_interval: 0, checkpoint_final: true}
fluid: {model: lbm_d3q19, nx: 8, ny: 8, nz: 9, tau: 1.0, top_wall_velocity: 0.001}
bodies:
  - {name: capsule, model: lsm_shell, center: [4, 4, 4.6], radius: 3.0, subdivisions: 1,
     layers: 2, layer_spacing: 1.5, k: 3.0e-2, mass: 4.0}
  - {name: substrate, model: lsm_substrate, nx: 10, ny: 10, nz: 2, k: 2.0e-4}
coupling: {model: bounce_back}
adhesion:
  - {name: bonds, model: bell, between: [capsule, substrate], k_on: 0.05}
