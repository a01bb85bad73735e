"""Peak memory of the large inputs and outputs (issue 26, item 10), each in a fresh process.

``python -m excit_cli.benchmarks.memory [--messages N] [--rows N] [--points N]`` measures the peak
RSS (resource.getrusage, ru_maxrss) of:

- reading a ROS 2 bag of N 6-joint JointState messages at 1 kHz through ``read_log`` (the bag
  is written first, one serialised message with its stamp patched, in a temporary folder);
- writing an approach.csv of N rows for co605 (``write_move_csv``);
- ``excit export --format ros2-bag`` of about N points of a co605 trajectory.

Each line gives the peak, the peak before the work (the imports), the difference per row and
the measured process's wall time (imports included). ``--only`` runs one of them (``bag``,
``approach``, ``export``). Not part of ``make bench``: at a million rows it takes about two
minutes; at ten million messages writing the bag alone takes several.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_PEAK = "import resource\ndef peak(): return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"

_WRITE_BAG = """
import struct, sys
import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
store = get_typestore(Stores.ROS2_HUMBLE); T = store.types
stamp = T["builtin_interfaces/msg/Time"](sec=1, nanosec=0)
msg = T["sensor_msgs/msg/JointState"](
    header=T["std_msgs/msg/Header"](stamp=stamp, frame_id=""),
    name=[f"joint{k}" for k in range(1, 7)], position=np.full(6, 0.1), velocity=np.zeros(6),
    effort=np.ones(6))
raw = bytearray(store.serialize_cdr(msg, msg.__msgtype__))
with Writer(sys.argv[2], version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
    c = w.add_connection("/joint_states", msg.__msgtype__, typestore=store)
    for i in range(int(sys.argv[1])):
        ns = 10**9 + i * 10**6
        struct.pack_into("<iI", raw, 4, ns // 10**9, ns % 10**9)
        w.write(c, ns, bytes(raw))
"""

_READ_BAG = (
    _PEAK
    + """import sys
from pathlib import Path
from excit_cli.formats.log_reader import read_log
before = peak()
log = read_log(Path(sys.argv[1]), [f"joint{k}" for k in range(1, 7)])
print(len(log.t), before, peak())
"""
)

_APPROACH = (
    _PEAK
    + """import sys
from excit_cli.files.outputs import write_move_csv
from excit_cli.inputs import resolve_inputs
from excit_cli.trajectory.moves import RestToRest
rows = int(sys.argv[1])
robot, limits = resolve_inputs("co605", None, None)
move = RestToRest(limits.q_min.copy(), limits.q_max.copy(), (rows - 1) * 0.001)
before = peak()
with open(sys.argv[2], "w") as f:
    write_move_csv(f, move, robot.joint_names, 0.001)
print(move.rows(0.001), before, peak())
"""
)

_EXPORT = (
    _PEAK
    + """import sys
from pathlib import Path
from excit_cli.commands.export import ExportRequest, run_export
from excit_cli.formats.ros2_bag import typestore
from excit_cli.inputs import resolve_inputs
resolve_inputs("co605", None, None), typestore()  # the imports, before the work
before = peak()
out = run_export(ExportRequest(Path(sys.argv[2]), "ros2-bag", Path(sys.argv[3]),
                               output_period=0.001, cycles=int(sys.argv[1])))
print(out.playback.rows, before, peak())
"""
)


def _run(code: str, *args: str) -> tuple[int, int, int, float]:
    """(rows, peak before the work [kB], peak [kB], wall time [s]) of ``code`` in a process."""
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", code, *args], check=True, capture_output=True, text=True
    )
    rows, before, after = (int(x) for x in done.stdout.split())
    return rows, before, after, time.perf_counter() - started


def _line(what: str, rows: int, before: int, after: int, wall: float) -> str:
    per = (after - before) * 1024 / rows
    return (
        f"{what}: {rows} rows, peak {after / 1024:.0f} MB ({before / 1024:.0f} MB before the "
        f"work), {per:.0f} B a row, {wall:.1f} s wall"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=1_000_000)
    parser.add_argument("--rows", type=int, default=1_000_000)
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--only", choices=("bag", "approach", "export"), default=None)
    args = parser.parse_args()
    wanted = {args.only} if args.only else {"bag", "approach", "export"}
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        if "bag" in wanted:
            started = time.perf_counter()
            subprocess.run(
                [sys.executable, "-c", _WRITE_BAG, str(args.messages), str(folder / "bag")],
                check=True,
            )
            print(
                f"bag of {args.messages} messages written in {time.perf_counter() - started:.0f} s"
            )
            print(_line("read_log of a 6-joint bag", *_run(_READ_BAG, str(folder / "bag"))))
        if "approach" in wanted:
            csv = str(folder / "approach.csv")
            print(_line("approach.csv (co605)", *_run(_APPROACH, str(args.rows), csv)))
        if "export" not in wanted:
            return
        opt = folder / "opt"
        subprocess.run(
            [sys.executable, "-m", "excit_cli", "optimize", "--robot", "co605", "--iterations",
             "1", "--population", "2", "--no-plots", "--out", str(opt)],
            check=True, capture_output=True,
        )  # fmt: skip
        cycles = str(max(1, round(args.points / 6000)))  # 6000 points a 6 s period at 1 ms
        coefficients, bag = str(opt / "coefficients.yaml"), str(folder / "export")
        print(_line("export --format ros2-bag (co605)", *_run(_EXPORT, cycles, coefficients, bag)))


if __name__ == "__main__":
    main()
