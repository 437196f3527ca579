flud: {model: lbm_d3q19}
