# The paper's experiment (sections 2.2, 2.3 and Table 1): a fluid-filled capsule of three
# 642-node layers, R = 12.5 dx, on a 72 x 42 x 9 lattice-spring substrate, Bell bonds, shear
# flow switched on at t_start = 1.5e5 steps, 2e6 steps in all.
#   capsim check examples/paper/paper.yaml        # both forms of the controls, Ca, Re, units
#   capsim run   examples/paper/paper.yaml --out out/paper
#   capsim run   examples/paper/paper.yaml --set study.time_compression=20 --out out/paper-s20
# Differences from the paper, each explained in docs/reproduction.md:
#  * The lattice is 70 x 40 x 53: the paper's fluid box has 46 node planes above the
#    substrate (channel H = 45 dx); here the 8 dx of substrate below its top surface are inside
#    the lattice as solid cells (substrate top at z = 7.5, top wall at z = 52.5: H = 45).
#  * Node mass 3.06 (neutrally buoyant shell) instead of M = 1, which the explicit coupling's
#    stability guard refuses for this shell (smallest stable mass 2.91;
#    docs/modules/coupling_bounce_back.md).
#  * internal_damping 0.05 on the shell (not in the paper): with the neutrally buoyant mass the
#    paper's shell is unstable in our coupling below s ~ 20 (a breathing mode of the
#    fluid-filled shell grows from round-off); damping relative to the shell's rigid motion
#    removes it without dragging the rolling capsule (docs/modules/coupling_bounce_back.md,
#    "Soft shells").
#  * The controls below give the raw values: E_cap from k_cap = 0.8e-4 (Phi = 0.62 with the
#    paper's kappa = 3e-7), gamma_dot_0 = V_w/H = 1e-4/45 per step.
run: {steps: 2000000, seed: 1, threads: 2, check_interval: 1000}
output: {timeseries_interval: 2000, snapshot_interval: 0, checkpoint_interval: 200000}
fluid:
  model: lbm_d3q19
  nx: 70
  ny: 40
  nz: 53
  tau: 1.0
  top_wall_start_step: 150000
bodies:
  - name: capsule
    model: lsm_shell
    center: [35, 20, 22.0]   # lowest point 2 dx (= l_eq) above the substrate top at 7.5
    radius: 12.5
    layers: 3
    layer_spacing: 1.5
    subdivisions: 3
    k: 0.8e-4
    mass: 3.06
    internal_damping: 0.05
  - name: substrate
    model: lsm_substrate
    nx: 72
    ny: 42
    nz: 9
    origin: [-0.5, -0.5, -0.5]
coupling: {model: bounce_back, average_two_steps: true}
adhesion:
  - {name: bonds, model: bell, between: [capsule, substrate], l_eq: 2.0, r0_kappa_over_kT: 0.9,
     u_s_over_kappa: 14.4, l_s: 0.75}
study:
  capsule: capsule
  substrate: substrate
  adhesion: bonds
  shear_rate: 0.16     # gamma_dot / gamma_dot_0   (Figs. 7-9)
  E: 0.073             # E_sub / E_cap
  Phi: 0.62            # kappa N / (E_cap h)
  k_off: 7.6           # k_off / gamma_dot_0
  k_on: 1.0e-3         # 1/dt
  time_compression: 1
  profile_step: 1100000   # Fig. 4: t = 1.1e6 steps
