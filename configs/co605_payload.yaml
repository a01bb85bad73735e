schema: excit.limits/1
units: deg
# HSR-CO605 payload identification (paper Table XIII): joints 1 and 2 held still, joint 3 in
# [160, 200] deg, joints 4-6 as in Table XIII; velocity and acceleration bounds of Table I.
joints:
  joint1: {fixed: 82}
  joint2: {fixed: -107}
  joint3: {position: [160, 200], velocity: [-230, 230], acceleration: [-780, 780]}
  joint4: {position: [-170, 170], velocity: [-230, 230], acceleration: [-780, 780]}
  joint5: {position: [-115, 115], velocity: [-230, 230], acceleration: [-780, 780]}
  joint6: {position: [-170, 170], velocity: [-230, 230], acceleration: [-780, 780]}
