schema: excit.limits/1
units: deg
# HSR-CO605, paper Table I (bounds for the body-model excitation)
joints:
  joint1: {position: [-160, 160], velocity: [-110, 110], acceleration: [-380, 380]}
  joint2: {position: [-160, -30], velocity: [-110, 110], acceleration: [-380, 380]}
  joint3: {position: [-20, 220], velocity: [-230, 230], acceleration: [-780, 780]}
  joint4: {position: [-170, 170], velocity: [-230, 230], acceleration: [-780, 780]}
  joint5: {position: [-115, 115], velocity: [-230, 230], acceleration: [-780, 780]}
  joint6: {position: [-170, 170], velocity: [-230, 230], acceleration: [-780, 780]}
