# A scene without an lsm_shell body: `capsim calibrate shell` must name the key it looked for.
fluid: {model: lbm_d3q19, nx: 8, ny: 8, nz: 8, tau: 1.0}
