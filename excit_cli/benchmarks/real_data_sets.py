"""Public real robot data sets for ``real_data``: where they live, their license and split.

Never shipped or committed: each data set is read from a local copy of its authors' repository
(a bare git directory, e.g. one ``git clone --mirror`` made, or a checkout) and converted into
excit log CSVs in a cache folder outside the project. Each :class:`DataSet` records its
authors' published figure with its exact source and how they define it, so that our prediction
can be scored as they score.

Log CSVs written: header ``t`` [s] (from the first sample), ``q_<joint>`` [rad], ``qd_<joint>``
[rad/s] (the velocities the data set logs, read with ``--velocities logged``), ``tau_<joint>``
[N m] (measured link-side torques, or motor currents [A] where the identify options carry the
authors' drive gains as ``--torque-scale`` [N m/A]). Each of the authors' logs is converted
once, whole, with the joints it logs; their split is excit's own windows on the identify
command line (``LOG@rows=FIRST:STOP``), so the printed command reproduces it.
"""

from __future__ import annotations

import hashlib
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from excit_cli.arrays import FloatArray
from excit_cli.errors import ExcitError

LFS_POINTER = b"version https://git-lfs.github.com/spec/v1"


class DataSetError(ExcitError):
    """A data set's local copy cannot be read (missing file, Git LFS pointer, format)."""


@dataclass(frozen=True)
class Source:
    """A local copy of a repository: a bare git directory (``git_dir``) or a folder of files."""

    path: Path
    git_dir: bool

    @classmethod
    def at(cls, path: Path) -> Source:
        bare = (path / "HEAD").is_file() and (path / "objects").is_dir()
        return cls(path, bare)

    def has(self, rel: str) -> bool:
        if not self.git_dir:
            return (self.path / rel).is_file()
        return self._git("cat-file", "-e", f"HEAD:{rel}", check=False).returncode == 0

    def read(self, rel: str) -> bytes:
        """The file's bytes; a Git LFS pointer is resolved from the history of a git directory."""
        if not self.git_dir:
            if not (self.path / rel).is_file():
                raise DataSetError(f"{self.path}: no file {rel}")
            data = (self.path / rel).read_bytes()
            if data.startswith(LFS_POINTER):
                raise DataSetError(
                    f"{self.path / rel} is a Git LFS pointer: run `git lfs pull` in {self.path}"
                )
            return data
        data = self._git("show", f"HEAD:{rel}").stdout
        return self._from_history(rel, data) if data.startswith(LFS_POINTER) else data

    def _from_history(self, rel: str, pointer: bytes) -> bytes:
        """The blob an LFS pointer names (sha256 checked), from a commit before the move to LFS."""
        oid = next(
            (ln.split(b":", 1)[1].decode() for ln in pointer.split() if ln.startswith(b"sha256:")),
            "",
        )
        commits = self._git("log", "--all", "--format=%H", "--", rel).stdout.decode().split()
        for commit in commits:
            blob = self._git("show", f"{commit}:{rel}", check=False)
            if blob.returncode == 0 and hashlib.sha256(blob.stdout).hexdigest() == oid:
                return blob.stdout
        raise DataSetError(
            f"{self.path}: {rel} is a Git LFS pointer (sha256 {oid}) and no commit holds the "
            "file itself: clone with git-lfs installed and run `git lfs pull`"
        )

    def _git(self, *args: str, check: bool = True) -> subprocess.CompletedProcess[bytes]:
        run = subprocess.run(["git", f"--git-dir={self.path}", *args], capture_output=True)
        if check and run.returncode != 0:
            raise DataSetError(f"{self.path}: git {' '.join(args)}: {run.stderr.decode().strip()}")
        return run


@dataclass(frozen=True)
class Case:
    """One identify call of a data set: logs, validation log, the options the data needs.

    Attributes:
        split: the split in words (which runs or rows identify, which validate).
        logs, validate: log paths as identify reads them, a window after an ``@``.
        robot_args: ``--robot NAME`` or ``--urdf PATH`` (a URDF read from the source).
        args: identify options the data set needs (``--non-periodic``, ``--torque-scale``).
        authors: the authors' published figure for this split [fraction], or None.
    """

    name: str
    split: str
    logs: tuple[Path, ...]
    validate: Path
    robot_args: tuple[str, ...]
    args: tuple[str, ...]
    authors: float | None


@dataclass(frozen=True)
class DataSet:
    """A public data set with its authors' published figure and their metric.

    Attributes:
        marker: a file whose presence identifies a local copy of the repository.
        figure_source: where the authors' figure is published (file, table, line).
        metric: how the authors define their error figure.
        score: their metric (a fraction) on (K, n) measured and predicted validation torques.
        convert: (source, cache folder) -> the cases, with their CSVs written.
    """

    name: str
    repo: str
    marker: str
    license: str
    robot: str
    figure_source: str
    metric: str
    score: Callable[[FloatArray, FloatArray], float]
    convert: Callable[[Source, Path], list[Case]]


def write_log(
    path: Path,
    t: FloatArray,
    q: FloatArray,
    tau: FloatArray,
    names: list[str],
    qd: FloatArray | None = None,
) -> Path:
    """An excit log CSV: t [s] from the first sample, q_<joint> [rad], qd_<joint> [rad/s] (when
    given), tau_<joint> [N m or A]."""
    speeds = [] if qd is None else [f"qd_{n}" for n in names]
    header = ",".join(["t", *(f"q_{n}" for n in names), *speeds, *(f"tau_{n}" for n in names)])
    table = np.column_stack([t - t[0], q, *([] if qd is None else [qd]), tau])
    np.savetxt(path, table, delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def stacked_relative(measured: FloatArray, predicted: FloatArray, every: int = 1) -> float:
    """||tau_m - tau_p|| / ||tau_m|| over every ``every``-th sample, all joints stacked."""
    m, p = measured[::every], predicted[::every]
    return float(np.linalg.norm(m - p) / np.linalg.norm(m))


def per_joint_relative(measured: FloatArray, predicted: FloatArray) -> FloatArray:
    """(n,) ||tau_m,j - tau_p,j|| / ||tau_m,j|| per joint."""
    norms = np.linalg.norm(measured, axis=0)
    return np.asarray(np.linalg.norm(measured - predicted, axis=0) / norms, dtype=np.float64)


# Every data set logs its robot's own velocity estimate (encoders at the controller's rate and
# true instants); on all three it predicts the validation torques better than differentiating
# the logged positions (docs/files.md, "Real data").
LOGGED = ("--velocities", "logged")

# --- KUKA LWR4+ (FloBaRoID) ---------------------------------------------------------------

KUKA_JOINTS = [f"lwr_{k}_joint" for k in range(7)]
# FloBaRoID identifier.py, estimateValidationTorques: skipSamples = 8 (every 9th sample)
KUKA_EVERY = 9


def _kuka(source: Source, cache: Path) -> list[Case]:
    urdf = cache / "kuka_lwr4.urdf"
    urdf.write_bytes(source.read("model/kuka_lwr4.urdf"))
    logs = {}
    for k in (1, 2, 3):
        npz = cache / f"measurements_{k}.npz"
        npz.write_bytes(source.read(f"data/KUKA/HW/measurements_{k}.npz"))
        logs[k] = convert_flobaroid(npz, cache / f"kuka_m{k}.csv", KUKA_JOINTS)
    split = "identify measurements_2 + _3, validate measurements_1 (examples/identify_kuka_lwr4.sh)"
    return [
        Case(
            "kuka-lwr4",
            split,
            (logs[2], logs[3]),
            logs[1],
            ("--urdf", str(urdf)),
            ("--non-periodic", *LOGGED),
            0.0281,
        )
    ]


def convert_flobaroid(npz: Path, out: Path, names: list[str]) -> Path:
    """A FloBaRoID measurements file (times [s], positions [rad], velocities [rad/s], torques
    [N m]) as a log CSV."""
    with np.load(npz) as data:
        missing = {"times", "positions", "velocities", "torques"} - set(data.files)
        if missing:
            raise DataSetError(f"{npz}: no {', '.join(sorted(missing))} in the measurements file")
        t, q, qd, tau = data["times"], data["positions"], data["velocities"], data["torques"]
    if q.shape[1] != len(names) or tau.shape != q.shape or qd.shape != q.shape or len(t) != len(q):
        raise DataSetError(f"{npz}: expected {len(names)} joints, got positions {q.shape}")
    return write_log(out, np.asarray(t, float), q, tau, names, qd)


# --- Franka Emika Panda (Gaz et al. 2019) -------------------------------------------------

PANDA_ARM = [f"panda_joint{k}" for k in range(1, 8)]
PANDA_LOG = "matlab/data/Exciting_Traj/Trajectory_1/rbt_log/exciting_traj_"
PANDA_SPLIT = 2.0 / 3.0  # of the run's duration: identify before, validate after


def _panda(source: Source, cache: Path) -> list[Case]:
    parts = {}
    for what in ("time", "positions", "velocity", "torques"):
        path = cache / f"panda_{what}.txt"
        path.write_bytes(source.read(f"{PANDA_LOG}{what}.txt"))
        parts[what] = path
    whole, first, second = convert_panda(
        parts["time"],
        parts["positions"],
        parts["torques"],
        cache / "panda_run.csv",
        PANDA_SPLIT,
        parts["velocity"],
    )
    args = ("--robot", "panda")
    options = ("--non-periodic", *LOGGED)
    return [
        Case(
            "panda-fit",
            "the whole run fits and scores (the authors' fit)",
            (whole,),
            whole,
            args,
            options,
            0.0141,
        ),
        Case(
            "panda-split",
            f"first {PANDA_SPLIT:.0%} of the run's duration identifies, the rest validates",
            (first,),
            second,
            args,
            options,
            None,
        ),
    ]


def rows_window(log: Path, first: int, stop: int | None) -> Path:
    """``log@rows=FIRST:STOP``: excit's window of data rows first <= r < stop (0-based)."""
    return Path(f"{log}@rows={first}:{'' if stop is None else stop}")


def convert_panda(
    time: Path,
    positions: Path,
    torques: Path,
    out: Path,
    split: float,
    velocities: Path | None = None,
) -> tuple[Path, Path, Path]:
    """Gaz et al.'s log (one value per line, 7 per sample) as one log CSV of the whole run.

    ``velocities``: their logged joint velocities [rad/s] (the same layout), written as qd.
    The log has the 7 arm joints only, as the robot logged them: the shipped panda model's
    finger joints are held by its limits file, so excit reads it without their columns.

    Returns:
        (the whole run, its stamps before ``split`` of its duration, the stamps from there on):
        the two parts as excit row windows of the one file (``out@rows=0:K``, ``out@rows=K:``).
    """
    t = np.loadtxt(time, ndmin=1)
    q = np.loadtxt(positions, ndmin=1)
    tau = np.loadtxt(torques, ndmin=1)
    qd = None if velocities is None else np.loadtxt(velocities, ndmin=1)
    n = len(PANDA_ARM)
    if q.size != n * t.size or tau.size != n * t.size:
        raise DataSetError(
            f"{positions.parent}: {t.size} stamps but {q.size} positions and {tau.size} torques "
            f"(expected {n} per stamp)"
        )
    if qd is not None and qd.size != q.size:
        raise DataSetError(f"{velocities}: {qd.size} velocities, expected {q.size} as positions")
    if np.any(np.diff(t) <= 0):
        # rows and stamps must agree for a row window to cut where the stamps do
        raise DataSetError(f"{time}: the stamps do not increase")
    speeds = None if qd is None else qd.reshape(-1, n)
    write_log(out, t, q.reshape(-1, n), tau.reshape(-1, n), PANDA_ARM, speeds)
    cut = int(np.searchsorted(t, t[0] + split * (t[-1] - t[0]), side="left"))
    return out, rows_window(out, 0, cut), rows_window(out, cut, None)


# --- UR10e (Mamedov & Mikhel 2020) --------------------------------------------------------

UR_JOINTS = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
]
UR_DATA = "dataset_ur10e/"
# main.m: path_to_est_data / path_to_val_data and their idxs, which parseURData.m reads as
# traj(idxs(1):idxs(2), :): MATLAB rows, 1-based, both ends included
UR_IDENTIFY = ("identification_data/ur-20_02_10-30sec_12harm.csv", 635, 3510)
UR_VALIDATE = ("validation_data/ur-20_01_17-ptp_10_points.csv", 700, 4200)


def _ur10e(source: Source, cache: Path) -> list[Case]:
    urdf = cache / "ur10e.urdf"
    urdf.write_bytes(source.read("URe/urdf/ur10e.urdf"))
    gains = drive_gains(source.read("UR10E_parameters.txt").decode())
    logs = []
    for rel, first, last in (UR_IDENTIFY, UR_VALIDATE):
        raw = cache / Path(rel).name
        raw.write_bytes(source.read(UR_DATA + rel))
        logs.append(convert_ur(raw, cache / f"ur10e_{raw.stem}.csv", first, last))
    split = (
        f"identify {Path(UR_IDENTIFY[0]).name} rows {UR_IDENTIFY[1]}-{UR_IDENTIFY[2]}, validate "
        f"{Path(UR_VALIDATE[0]).name} rows {UR_VALIDATE[1]}-{UR_VALIDATE[2]} (main.m, 1-based, "
        "inclusive: excit's 0-based rows=FIRST-1:LAST)"
    )
    scale = ",".join(f"{g:g}" for g in gains)
    return [
        Case(
            "ur10e",
            split,
            (logs[0],),
            logs[1],
            ("--urdf", str(urdf)),
            ("--non-periodic", "--torque-scale", scale, *LOGGED),
            None,
        )
    ]


def drive_gains(text: str) -> list[float]:
    """The ``drvGains = [...]`` line of the authors' UR10E_parameters.txt [N m/A]."""
    for line in text.splitlines():
        if line.strip().startswith("drvGains") and "[" in line:
            inside = line.split("[", 1)[1].split("]", 1)[0]
            return [float(v) for v in inside.split()]
    raise DataSetError("UR10E_parameters.txt: no drvGains line")


def convert_ur(raw: Path, out: Path, first: int, last: int) -> Path:
    """The authors' whole UR CSV as a log CSV, and their rows first..last as its window.

    Their columns (utils/data_processing/parseURData.m): t, q (6) [rad], qd (6), motor current
    i (6) [A], desired current, desired torque. The torque columns hold the currents, the qd
    columns their qd.

    Returns:
        ``out@rows=FIRST-1:LAST``: MATLAB's traj(first:last, :) (1-based, both ends included)
        is the 0-based data rows first-1 to last-1, so the stop, excluded, is ``last``.
    """
    table = np.loadtxt(raw, delimiter=",", ndmin=2)
    if table.shape[1] < 19:
        raise DataSetError(f"{raw}: {table.shape[1]} columns, expected at least 19")
    if not 1 <= first < last <= len(table):
        raise DataSetError(f"{raw}: rows {first}-{last} outside the file's {len(table)} rows")
    write_log(out, table[:, 0], table[:, 1:7], table[:, 13:19], UR_JOINTS, table[:, 7:13])
    return rows_window(out, first - 1, last)


DATA_SETS = (
    DataSet(
        "kuka-lwr4",
        "kjyv/FloBaRoID",
        "data/KUKA/HW/measurements_1.npz",
        "LGPL-3.0 (LICENSE.md)",
        "KUKA LWR4+, 7 joints, link-side joint torque sensors, 200 Hz",
        "documentation/TUTORIAL.md line 174: 'Relative validation error: 2.81%'",
        "||tau_est - tau_meas||_F / ||tau_meas||_F x 100 over every 9th validation sample "
        "(identifier.py, estimateValidationTorques, skipSamples = 8)",
        lambda m, p: stacked_relative(m, p, KUKA_EVERY),
        _kuka,
    ),
    DataSet(
        "panda",
        "marcocognetti/FrankaEmikaPandaDynModel",
        PANDA_LOG + "torques.txt",
        "GPL-3.0 (LICENSE)",
        "Franka Emika Panda, 7 joints, link-side joint torque sensors, ~1 kHz (jittered stamps)",
        "pdf/RA-L_2019_PandaDynIdent_SUPPLEMENTARY_MATERIAL.pdf, p. 1, Sec. II (after Table II): "
        "'the relative error percentage is 1.41%' (classical LS, pi_CLS, on this run)",
        "relative error percentage of the stacked torques, taken as ||tau - Y pi|| / ||tau|| x 100 "
        "over every sample of the run (the RA-L paper's definition is not in the repository)",
        stacked_relative,
        _panda,
    ),
    DataSet(
        "ur10e",
        "shamilmamedov/dynamic_calibration",
        "UR10E_parameters.txt",
        "none stated (no LICENSE file)",
        "UR10e, 6 joints, motor currents x the authors' drive gains, ~100 Hz (jittered stamps)",
        "none published in the repository: validate_dynamic_params.m computes rre per joint but "
        "no figure is given (paper: Mamedov & Mikhel, Front. Robot. AI 7:571574, 2020)",
        "rre_j = 100 ||tau_m,j - tau_p,j|| / ||tau_m,j|| per joint on every validation sample "
        "(validate_dynamic_params.m); mean over joints here",
        lambda m, p: float(np.mean(per_joint_relative(m, p))),
        _ur10e,
    ),
)
