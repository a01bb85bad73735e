schema: excit.limits/1
units: deg
# UR5 (example-robot-data ur_description/urdf/ur5_robot.urdf) body-model excitation bounds,
# strictly inside the URDF limits (+-360 deg, elbow +-180 deg; 3.15/3.2 rad/s = 180/183 deg/s).
joints:
  shoulder_pan_joint:  {position: [-170, 170], velocity: [-120, 120], acceleration: [-400, 400]}
  shoulder_lift_joint: {position: [-170, 170], velocity: [-120, 120], acceleration: [-400, 400]}
  elbow_joint:         {position: [-150, 150], velocity: [-120, 120], acceleration: [-400, 400]}
  wrist_1_joint:       {position: [-170, 170], velocity: [-150, 150], acceleration: [-600, 600]}
  wrist_2_joint:       {position: [-170, 170], velocity: [-150, 150], acceleration: [-600, 600]}
  wrist_3_joint:       {position: [-170, 170], velocity: [-150, 150], acceleration: [-600, 600]}
