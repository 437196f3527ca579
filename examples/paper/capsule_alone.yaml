# The paper's capsule (R = 12.5 dx, 3 x 642 nodes, k_cap 0.8e-4, neutrally buoyant node mass
# 3.06) alone in quiescent fluid (34^3 lattice, walls top and bottom, no flow, no substrate,
# no adhesion): nothing should move. It shows the coupling's breathing instability of soft
# shells (docs/modules/coupling_bounce_back.md, "Soft shells"): at these uncompressed values the
# kinetic energy grows from round-off (~1e-20) by e every ~900 steps; a stiffer shell
# (the compressed paper: k x s for s >= 50) or a lighter node (M <= 2.5, below the guard's
# conservative minimum: add --set coupling.check_stability=false) stays at rest.
#   capsim run examples/paper/capsule_alone.yaml --out out/capsule_alone
#   capsim run examples/paper/capsule_alone.yaml --set bodies.capsule.k=8e-3 --out out/capsule_alone_k8e-3
# Watch capsule.e_kinetic in timeseries.csv.
run: {steps: 12000, seed: 1, threads: 1, check_interval: 1000}
output: {timeseries_interval: 500, snapshot_interval: 0, plots: false}
fluid:
  model: lbm_d3q19
  nx: 34
  ny: 34
  nz: 34
  tau: 1.0
bodies:
  - name: capsule
    model: lsm_shell
    center: [17, 17, 17]
    radius: 12.5
    layers: 3
    layer_spacing: 1.5
    subdivisions: 3
    k: 0.8e-4
    mass: 3.06
coupling: {model: bounce_back}
