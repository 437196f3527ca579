fluid: {model: lbm_d3q19, nx: 8, ny: 8, nz: 8, tau: 0.5}
