"""FloBaRoID's measurements file: a numpy ``.npz`` archive of one recording, joints in model order.

FloBaRoID (github.com/kjyv/FloBaRoID, an identification toolkit) records a run with
``excite.py`` and keeps it as ``np.savez`` arrays (its ``identification/data.py`` reads them
back by these keys): ``times`` (N,) [s], ``positions`` (N, n) [rad or m], ``velocities``
(N, n) [rad/s or m/s] and ``torques`` (N, n) [N m or N], column j being the model's j-th
joint; ``*_raw`` copies, ``accelerations`` (FloBaRoID's own derivative of the filtered
velocities), ``frequency`` [Hz] and the floating base's ``base_*`` and ``contacts`` may be there
too and are not used (``contacts`` is a pickled object: nothing is ever unpickled). The joints
are the URDF's movable joints in order, as excit reads them; t counts from the first sample.
Without ``velocities`` the log has none (``--velocities differentiate``).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from excit_cli.errors import LogError
from excit_cli.formats.log_samples import LogQuery, LogSamples

REQUIRED = ("times", "positions", "torques")


def _arrays(path: Path) -> dict[str, np.ndarray]:
    """The used arrays of the archive as float64 (``velocities`` only if it is there)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [key for key in REQUIRED if key not in data.files]
            if missing:
                raise LogError(
                    path,
                    f"no {', '.join(missing)} in the measurements file (it holds "
                    f"{', '.join(sorted(data.files)) or 'nothing'}); a FloBaRoID file has "
                    "times, positions, velocities and torques",
                )
            keys = [*REQUIRED, *(["velocities"] if "velocities" in data.files else [])]
            return {key: np.asarray(data[key], dtype=np.float64) for key in keys}
    except LogError:
        raise
    except Exception as exc:  # numpy raises ValueError, OSError, zipfile.BadZipFile, ...
        raise LogError(path, f"cannot read the npz file ({type(exc).__name__}: {exc})") from exc


class FloBaRoIDLog:
    """The reader of FloBaRoID measurements files (:mod:`excit_cli.formats.flobaroid`)."""

    name = "flobaroid"
    description = "FloBaRoID measurements .npz (times, positions, velocities, torques)"

    def sniff(self, path: Path) -> float:
        """1 for a zip archive named ``.npz`` (what ``np.savez`` writes), else 0."""
        return 1.0 if path.suffix.lower() == ".npz" and zipfile.is_zipfile(path) else 0.0

    def read(self, path: Path, query: LogQuery) -> LogSamples:
        """The samples of the archive, column j the j-th of ``query.joint_names``.

        Raises:
            LogError: ``--columns`` given, an unreadable archive, a key missing, shapes that
                do not fit the joints, or a value that is not finite.
        """
        if query.columns is not None:
            raise LogError(
                path,
                "--columns is for CSV logs; a FloBaRoID file's columns are the joints in order",
            )
        arrays = _arrays(path)
        names, t = query.joint_names, arrays["times"]
        rows = t.shape[0] if t.ndim == 1 else -1
        for key, values in arrays.items():
            expected = (rows,) if key == "times" else (rows, len(names))
            if values.shape != expected:
                raise LogError(
                    path,
                    f"{key} has shape {values.shape}; expected {expected} for {rows} samples of "
                    f"the robot's {len(names)} joints ({', '.join(names)})",
                )
            bad = np.argwhere(~np.isfinite(values.reshape(rows, -1)))
            if bad.size:
                r, c = (int(v) for v in bad[0])
                where = key if key == "times" else f"{key}[{names[c]}]"
                raise LogError(path, f"sample {r + 1}, {where}: not a finite number")
        qd = arrays.get("velocities")
        labels = ["times"] + [
            f"{key}[{name}]"
            for key in ("positions", "torques", *(["velocities"] if qd is not None else []))
            for name in names
        ]
        linenos = np.arange(1, rows + 1)
        return LogSamples(
            names,
            t - t[0],
            arrays["positions"],
            arrays["torques"],
            qd,
            None,
            tuple(labels),
            linenos,
        )


READER = FloBaRoIDLog()
