"""Robot-side formats: what a controller plays (ROS 2, URScript) and what it records (bags, RTDE).

Out: :mod:`playback` samples the motion once (approach, the trajectory's cycles, retreat, on the
controller's period); the export formats (:mod:`exports`, the registry; the protocol in
:mod:`export_format`) write it: :mod:`ros2_trajectory`, :mod:`ros2_bag`, :mod:`urscript`.
In: the log readers (:mod:`logs`, the registry; the protocol in :mod:`log_samples`) read a log's
samples: :mod:`csv_log`, :mod:`rtde`, :mod:`ros2_bag_log`, :mod:`flobaroid`; all end in the
same checks (:mod:`log_file`, :mod:`log_columns`, :mod:`damaged_rows`):
:func:`log_reader.read_log` gives the :class:`~excit_cli.domain.logs.JointLog` the
identification works on, windowed by :mod:`log_window`.
"""
