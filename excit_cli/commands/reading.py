"""What ``excit identify`` and ``excit calibrate`` are both asked: how the logs are read and
processed (:class:`ReadingOptions`), and the run they record (:class:`RunSetup`).

Each is one type for both commands, held by both
:class:`~excit_cli.commands.identify.IdentifyRequest` and
:class:`~excit_cli.commands.calibrate.CalibrateRequest` (calibrate hands its own to the
identify request of its difference fit), and declared once on the command line
(:mod:`excit_cli.cli.reading`): every such option exists on both, with the same name, default
and checks. Importing this module is cheap (the command line builds its options from it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from excit_cli.choices import DEFAULT_TOPIC, PAIR_TOLERANCE

if TYPE_CHECKING:  # the annotations only: importing this module stays cheap
    from excit_cli.files.calibration import TorqueScaleSpec
    from excit_cli.files.limits import HoldSpec
    from excit_cli.formats.log_columns import ColumnsSpec


@dataclass(frozen=True)
class RunSetup:
    """The run the logs record and how its runs are paired (each field is the option of its
    name, on identify and on calibrate).

    Attributes:
        robot, urdf: a shipped robot's name, or a URDF path (which wins); None: co605.
        coefficients: coefficients.yaml of the run (its period, harmonics and holds).
        period: trajectory period T_f [s], without ``coefficients``.
        harmonics: harmonics kept with ``period``.
        payload_frame: the frame carrying the payload (None: the last joint's).
        hold: ``joint=value,...`` for joints the limits leave out [``reading.units``; m if
            prismatic].
        hold_tolerance: how far a held joint may be logged from its hold [``reading.units``; m
            if prismatic] (None: 0.01).
        pair_tolerance: a loaded and an unloaded run's RMS position mismatch allowed, a
            fraction of each moving joint's range.
        load_friction: difference fits: fit per-joint viscous and Coulomb friction differences.
        friction_load: Coulomb friction c |tau_load| sign(qd), two-step fit (None: the
            command's default: identify's off for a body, on for a difference fit;
            calibrate's off).
        plots: write the figures (False: ``--no-plots``).
        config: the cell config, for its log windows (its other settings are in the fields).
    """

    robot: str | None = None
    urdf: Path | None = None
    coefficients: Path | None = None
    period: float | None = None
    harmonics: int = 4
    payload_frame: str | None = None
    hold: HoldSpec | None = None
    hold_tolerance: float | None = None
    pair_tolerance: float = PAIR_TOLERANCE
    load_friction: bool = True
    friction_load: bool | None = None
    plots: bool = True
    config: Path | None = None


@dataclass(frozen=True)
class ReadingOptions:
    """How the logs are read and processed (each field is the option of its name).

    ``columns`` and ``torque_scale`` are the option texts, or typed (a cell config's mapping,
    gains or calibration path); they are parsed once the robot is known, so their errors come
    after those of the robot and the coefficients.

    Attributes:
        log_format: the logs' format, a name of :data:`excit_cli.formats.logs.LOG_READERS`
            (None: each log's own, recognised from its contents).
        units: the logs' position units, 'rad' | 'deg'.
        columns: column mapping ``t=time,q_joint1=pos1,...`` (or indices).
        torque_scale: per-joint gains ``k1,k2,...`` or a calibration.yaml (tau = k x logged).
        topic: JointState topic of a ROS 2 bag log.
        start, end: the part of the (loaded) log read [s, the log's clock].
        unloaded_start, unloaded_end: the part of the unloaded log read [s, its clock].
        non_periodic: Butterworth filter and differences instead of the periodic DFT.
        cutoff: low-pass cutoff of ``non_periodic`` [Hz] (None: min(10, 0.2 x processed rate)).
        decimation: ``non_periodic``: keep every Nth sample (None: rate / (10 x cutoff)).
        settle_periods: periodic logs: whole periods dropped at the start.
        velocities: 'logged' | 'differentiate' (None: differentiate).
    """

    log_format: str | None = None
    units: str = "rad"
    columns: ColumnsSpec | None = None
    torque_scale: TorqueScaleSpec | None = None
    topic: str = DEFAULT_TOPIC
    start: float | None = None
    end: float | None = None
    unloaded_start: float | None = None
    unloaded_end: float | None = None
    non_periodic: bool = False
    cutoff: float | None = None
    decimation: int | None = None
    settle_periods: int = 1
    velocities: str | None = None

    def check_source(self) -> None:
        """Refuse an unknown ``log_format`` and a ``topic`` no ROS 2 topic can have.

        Raises:
            UnknownChoiceError: the format (the message lists the registered ones).
            SettingsError: the topic.
        """
        from excit_cli.formats.logs import get_reader  # the readers: numpy and rosbags
        from excit_cli.formats.ros2_bag import check_topic

        if self.log_format is not None:
            get_reader(self.log_format)
        check_topic(self.topic)
