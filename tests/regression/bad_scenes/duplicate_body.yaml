bodies: [{name: a, model: lsm_shell}, {name: a, model: lsm_shell}]
