bodies: {name: a, model: lsm_shell}
