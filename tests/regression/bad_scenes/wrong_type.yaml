fluid: {model: lbm_d3q19, nx: eight}
