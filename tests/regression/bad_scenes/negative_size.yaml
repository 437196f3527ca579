fluid: {model: lbm_d3q19, nx: -4, ny: 8, nz: 8}
