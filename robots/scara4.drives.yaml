schema: excit.drives/1
# Drive-side parameters of scara4 for simulation (plausible estimates).
# viscous/coulomb equal the <dynamics damping/friction> values in scara4.urdf.
# joint3 is prismatic: armature in kg, viscous in N s/m, coulomb in N.
units:
  armature: "kg m^2 (revolute) / kg (prismatic), link side"
  viscous: "N m s/rad (revolute) / N s/m (prismatic)"
  coulomb: "N m (revolute) / N (prismatic)"
joints:
  joint1: {armature: 0.6, viscous: 1.0, coulomb: 3.0}
  joint2: {armature: 0.2, viscous: 0.6, coulomb: 2.0}
  joint3: {armature: 2.0, viscous: 20.0, coulomb: 15.0}
  joint4: {armature: 0.005, viscous: 0.05, coulomb: 0.3}
