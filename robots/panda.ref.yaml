# Franka Panda from PyPI's example-robot-data; the two finger joints (one a mimic) are held
# fixed by configs/panda_body.yaml.
package: example-robot-data
path: robots/panda_description/urdf/panda.urdf
