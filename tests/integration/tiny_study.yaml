# A capsule over a substrate with Bell bonds in a 24 x 24 x 20 box and a study section: the
# small study scene of test_outputs and regression:usability_from (which set their own
# run.steps, intervals and study keys on top).
run: {steps: 60, seed: 3}
output: {timeseries_interval: 20}
fluid: {model: lbm_d3q19, nx: 24, ny: 24, nz: 20, tau: 1.0, top_wall_start_step: 10}
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 12, 11.0], radius: 6.0, subdivisions: 2,
     k: 0.05, mass: 3.0}
  - {name: substrate, model: lsm_substrate, nx: 26, ny: 26, nz: 4, origin: [-0.5, -0.5, -0.5],
     k: 0.01}
coupling: {model: bounce_back}
adhesion:
  - {name: glue, model: bell, between: [capsule, substrate], kappa: 1.0e-4, k_on: 2.0e-2,
     k_off: 5.0e-3}
study: {capsule: capsule, substrate: substrate, adhesion: glue, shear_rate: 1.0}
