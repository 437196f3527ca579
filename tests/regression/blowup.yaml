# A deliberately unstable fluid: a huge body force in a fully periodic box. The run must stop
# with a numerical-failure message (exit code 3), keeping the outputs written before.
run: {steps: 2000, check_interval: 10}  # checkpoints (every 2 steps) are checked too
output: {timeseries_interval: 1, checkpoint_interval: 2}
fluid: {model: lbm_d3q19, nx: 4, ny: 4, nz: 4, tau: 0.51, bottom_wall: false, top_wall: false,
        body_force: [0.3, 0.2, 0.1], mach_warning: 10}
