fluid: {model: lbm_d3q19, nx: [8, 8
