schema: excit.limits/1
units: deg
# scara4 (robots/scara4.urdf) body-model excitation bounds, inside the URDF limits.
# units: deg applies to the revolute joints only; the prismatic joint3 is always
# in SI metres (position m, velocity m/s, acceleration m/s^2).
joints:
  joint1: {position: [-140, 140], velocity: [-180, 180], acceleration: [-600, 600]}
  joint2: {position: [-135, 135], velocity: [-240, 240], acceleration: [-800, 800]}
  joint3: {position: [-0.19, -0.01], velocity: [-0.5, 0.5], acceleration: [-2.0, 2.0]}  # metres
  joint4: {position: [-350, 350], velocity: [-600, 600], acceleration: [-2000, 2000]}
