# omega_max*dt far above the RK4 limit: refused before the run, naming bodies[0].k.
bodies: [{name: capsule, model: lsm_shell, k: 100.0}]
