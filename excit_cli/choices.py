"""The named choices of the command line, each defined once: a ``Literal`` type and its values.

The type is for signatures (mypy checks the literals written in code); the tuple is for
validating what the user typed (an :class:`~excit_cli.errors.UnknownChoiceError` lists it).
"""

from __future__ import annotations

from typing import Literal, get_args

# Which parameters the excitation and the identification are about: the robot's bodies
# (base parameters) or a payload on its flange (10 inertial parameters).
Model = Literal["body", "payload"]
MODELS: tuple[Model, ...] = get_args(Model)

# The excitation criterion of H_b (excitation/criteria.py, CRITERIA maps each to its function).
Criterion = Literal["cond", "logdet", "hadamard"]

# The least-squares estimator of the identification.
Estimator = Literal["lmi", "ols", "wls"]
ESTIMATORS: tuple[Estimator, ...] = get_args(Estimator)

# The Coulomb friction of the body model: one magnitude for both directions, or one per
# direction (identification: the fd column, docs/design.md "Offsets and direction-dependent
# friction").
Friction = Literal["symmetric", "asymmetric"]
FRICTIONS: tuple[Friction, ...] = get_args(Friction)

# The largest number of harmonics L accepted anywhere; the reasons are given where the
# trajectory model uses it (excit_cli.trajectory.fourier.MAX_HARMONICS).
MAX_HARMONICS = 100

# The JointState topic a ROS 2 bag log is read from unless --topic names another.
DEFAULT_TOPIC = "/joint_states"

# The RMS position mismatch allowed between a loaded and an unloaded run unless
# --pair-tolerance gives another, a fraction of each moving joint's range
# (identification/alignment.py pairs the runs).
PAIR_TOLERANCE = 0.01

# The reading options a cell config's ``log:`` mapping fixes (``excit.cell/1``; ``calibration``
# is its name for a --torque-scale calibration.yaml): the settings identify and calibrate take
# from it (files/cell_config.py reads them; the mapping also holds ``windows``).
CELL_LOG_OPTIONS = ("columns", "units", "torque_scale", "calibration")
