# Exact-restart scene: every kind of module with state -- fluid, capsule, substrate, the
# bounce-back coupling (two-step averaging) and Bell bonds forming and breaking under shear.
run: {steps: 600, seed: 11, threads: 1, check_interval: 50}
output: {timeseries_interval: 10}
fluid: {model: lbm_d3q19, nx: 24, ny: 20, nz: 18, tau: 1.0, top_wall_velocity: 0.004}
bodies:
  - {name: capsule, model: lsm_shell, center: [12, 10, 9.6], radius: 5.0, subdivisions: 2,
     layers: 2, layer_spacing: 1.5, k: 3.0e-2, mass: 4.0}
  - {name: substrate, model: lsm_substrate, nx: 26, ny: 22, nz: 4, k: 5.0e-4}
# The breathing check in 64-step windows, so that its state crosses every split; it never
# fires here (at 64 steps this settling capsule's start-up rises for 5 windows and would).
coupling: {model: bounce_back, breathing_window: 64, breathing_rise: 1.0e30}
adhesion:
  - {name: bonds, model: bell, between: [capsule, substrate], k_on: 0.02, k_off: 2.0e-3}
