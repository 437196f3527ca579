# The README's demo: the paper's capsule (R = 12.5 dx, 3 x 642 nodes) and controls in a
# smaller box (50 x 32 lattice nodes across instead of 70 x 40, channel H = 30 dx instead of
# 45, substrate 52 x 34 x 9), with the paper's 2e6 steps compressed 100 times
# (study.time_compression: rates x 100, step counts / 100). examples/paper/demo_sweep.yaml runs
# it at the paper's Fig. 3 shear rates 0.1 and 0.6 gamma_dot_0.
# The capsule is not smaller than the paper's: coarser shells (162 nodes per layer) fold at
# the contact rim under these bonds (docs/reproduction.md).
# Below s ~ 20 the shell needs --set bodies.capsule.internal_damping=0.05 (at s = 100 it is
# stable without; docs/modules/coupling_bounce_back.md, "Soft shells").
#   capsim run examples/paper/demo.yaml --set study.shear_rate=0.6 --out out/demo-roll
run: {steps: 2000000, seed: 1, threads: 1, check_interval: 1000}
output: {timeseries_interval: 5000, snapshot_interval: 0}
fluid:
  model: lbm_d3q19
  nx: 50
  ny: 32
  nz: 38          # substrate top at z = 7.5, top wall at 37.5: H = 30
  tau: 1.0
  top_wall_start_step: 150000
bodies:
  - name: capsule
    model: lsm_shell
    center: [25, 16, 22.0]   # lowest point 2 dx (= l_eq) above the substrate top
    radius: 12.5
    layers: 3
    layer_spacing: 1.5
    subdivisions: 3
    k: 0.8e-4
    mass: 3.06
  - name: substrate
    model: lsm_substrate
    nx: 52
    ny: 34
    nz: 9
    origin: [-0.5, -0.5, -0.5]
coupling: {model: bounce_back}
adhesion:
  - {name: bonds, model: bell, between: [capsule, substrate]}
study:
  shear_rate: 0.6
  E: 0.073
  Phi: 0.62
  k_off: 7.6
  k_on: 1.0e-3
  time_compression: 100
  profile_step: 1100000
