"""Robot-side formats: what a controller plays (ROS 2, URScript) and what it records (bags, RTDE).

Out: :mod:`playback` samples the motion once (approach, the trajectory's cycles, retreat, on the
controller's period); :mod:`ros2_trajectory`, :mod:`ros2_bag` and :mod:`urscript` write it.
In: :mod:`logs` sends a ROS 2 bag (:mod:`ros2_bag`) or a UR RTDE recorder CSV (:mod:`rtde`)
to its reader; both end in the same checks as excit's own log CSV (:mod:`log_file`,
:mod:`log_columns`, :mod:`damaged_rows`): :func:`log_reader.read_log` gives the
:class:`~excit_cli.domain.logs.JointLog` the identification works on, windowed by
:mod:`log_window`.
"""
