# A rigid sphere pulled through a periodic box of fluid by an applied force, the fluid held by
# the opposite body force (so that the box frame stays at rest on average): the sphere reaches
# the terminal velocity of a simple cubic array of spheres (docs/validation/rigid_body.md).
# 24^3 fully periodic D3Q19 lattice, tau 1; sphere radius 6 (volume fraction 0.065), neutrally
# buoyant, free; load_force 1e-3 along x, ramped over 500 steps.
# body_force = -load_force / fluid cells = -1e-3 / (24^3 - 905) = -7.74e-8.
# Run:   capsim run examples/rigid_sphere/scene.yaml --out out/rigid_sphere
# Check: capsim check examples/rigid_sphere/scene.yaml
run:
  steps: 10000
  seed: 1
  threads: 2
fluid:
  model: lbm_d3q19
  nx: 24
  ny: 24
  nz: 24
  tau: 1.0
  top_wall: false
  bottom_wall: false
  body_force: [-7.74e-8, 0, 0]
bodies:
  - name: sphere
    model: rigid_body
    shape: sphere
    center: [11.013, 11.013, 11.013]
    radius: 6.0
    subdivisions: 4
    motion: free
    load_force: [1.0e-3, 0, 0]
    load_ramp_steps: 500
coupling:
  model: bounce_back
output:
  timeseries_interval: 100
  snapshot_interval: 0
