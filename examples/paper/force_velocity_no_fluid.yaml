# The force-velocity curve without fluid (examples/paper/probe_no_fluid.yaml): the loads of
# examples/paper/force_velocity.yaml (x 400), bonds as written (paper) and born unstressed
# (tether). Results: docs/reproduction.md, part 3.
#   capsim sweep examples/paper/force_velocity_no_fluid.yaml
scene: probe_no_fluid.yaml
out: out/force_velocity_no_fluid
workers: 2
replicas: 1
grid:
  adhesion.bonds.bond_reference: [paper, tether]
  bodies.capsule.load_force: [[0, 0, 0], [0.0216, 0, 0], [0.0432, 0, 0], [0.086, 0, 0],
                              [0.172, 0, 0], [0.344, 0, 0]]
observables: [capsule.com_x, capsule.vcom_x, capsule.omega_y, bonds.bonds,
              bonds.tension_moment_y, bonds.mean_stretch_rear, bonds.mean_stretch_front,
              bonds.contact_radius_rms, capsule.com_z]
