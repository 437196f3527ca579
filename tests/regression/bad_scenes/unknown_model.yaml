fluid: {model: lbm_d3q27}
