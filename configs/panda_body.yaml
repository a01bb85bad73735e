schema: excit.limits/1
units: deg
# Franka Panda (example-robot-data panda_description/urdf/panda.urdf) body-model excitation bounds,
# strictly inside the URDF limits (j1,j3,j5,j7 +-166.0, j2 +-101.0, j4 [-176.0, -4.0], j6 [-1.0, 215.0] deg;
# velocity 2.175 rad/s = 124.6 deg/s for j1-j4, 2.61 rad/s = 149.5 deg/s for j5-j7).
joints:
  panda_joint1: {position: [-160, 160], velocity: [-110, 110], acceleration: [-400, 400]}
  panda_joint2: {position: [-95, 95], velocity: [-110, 110], acceleration: [-400, 400]}
  panda_joint3: {position: [-160, 160], velocity: [-110, 110], acceleration: [-400, 400]}
  panda_joint4: {position: [-170, -10], velocity: [-110, 110], acceleration: [-400, 400]}
  panda_joint5: {position: [-160, 160], velocity: [-140, 140], acceleration: [-600, 600]}
  panda_joint6: {position: [5, 210], velocity: [-140, 140], acceleration: [-600, 600]}
  panda_joint7: {position: [-160, 160], velocity: [-140, 140], acceleration: [-600, 600]}
  # The fingers are prismatic: the fixed values are in metres even though units: deg.
  panda_finger_joint1: {fixed: 0.02}
  panda_finger_joint2: {fixed: 0.02}
