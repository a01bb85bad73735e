schema: excit.drives/1
# Drive-side parameters of co605 for simulation (plausible estimates for harmonic-drive cobot joints).
# viscous/coulomb equal the <dynamics damping/friction> values in co605.urdf.
units: {armature: kg m^2 (link side), viscous: N m s/rad, coulomb: N m}
joints:
  joint1: {armature: 0.8, viscous: 2.0, coulomb: 5.0}
  joint2: {armature: 0.9, viscous: 2.5, coulomb: 5.5}
  joint3: {armature: 0.45, viscous: 1.5, coulomb: 3.5}
  joint4: {armature: 0.15, viscous: 0.8, coulomb: 2.0}
  joint5: {armature: 0.12, viscous: 0.7, coulomb: 1.8}
  joint6: {armature: 0.06, viscous: 0.5, coulomb: 1.2}
