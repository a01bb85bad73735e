# UR5 from PyPI's example-robot-data (installed with `pip install example-robot-data`).
package: example-robot-data
path: robots/ur_description/urdf/ur5_robot.urdf
