"""Size budgets checked before any work starts (issue 11, item 3).

Every size a command will allocate or write grows with its options (period / sample period,
cycles, dry-run scale, population, rate x periods). Each is estimated once, from the options
alone, and refused up front when it is above its limit, with a message giving the size and the
limit, instead of a MemoryError after minutes and gigabytes. The limits are generous for real
use; each says why it is what it is. A write that runs out of room all the same (a full disk, a
quota, a file size limit) is reported with the room there was (:func:`write_failure`).
"""

from __future__ import annotations

import errno
import math
import resource
import shutil
from pathlib import Path

from excit_cli.errors import SettingsError

# Rows of H_b (samples per period x moving joints). The paper's runs have 750 x 6 = 4500 rows;
# 500 000 rows is a 1 kHz grid over an 83 s period for 6 joints (100x the paper). Measured at
# 498 000 rows (co605, 2 candidates, no iteration): 17 s and 1.37 GB peak RSS, so a run at the
# limit stays within the memory of a laptop; its time grows with the evaluations asked for.
MAX_HB_ROWS = 500_000

# TLBO population. The paper uses 15 to 100 candidates; 10 000 is 100x that. Every candidate
# costs one H_b per phase, so a larger population only spends time and memory without a
# measurable gain.
MAX_POPULATION = 10_000

# Rows of one written table (trajectory.csv, dry_run.csv, approach.csv, retreat.csv). 10 million
# rows is 2.8 h of a 1 kHz controller (e.g. a 6 s trajectory for 1666 cycles); writing them
# takes about 90 s (np.savetxt, ~9 us a row for 6 joints) and ~4 GB of disk.
MAX_OUTPUT_ROWS = 10_000_000

# Bytes of one run's whole set on disk (estimated with BYTES_PER_VALUE): two tables at the row
# limit for a 6-joint robot (9.1 GB) fit, a mistake of orders of magnitude does not.
MAX_OUTPUT_BYTES = 10_000_000_000

# Rows of a simulated log. The torques come from one RNEA call per sample and the log and its
# truth are held in memory (7 arrays of rows x joints). Measured at 204 000 rows (co605):
# 5.6 s and 295 MB peak RSS (180 MB of it the imports), so 2 million rows (33 min at 1 kHz,
# 20x a long identification log) take about a minute and 1.3 GB.
MAX_LOG_ROWS = 2_000_000

# Processes evaluating candidates (--processes of optimize and benchmark): this one and forked
# workers. A worker shares the problem with this process (fork, copy on write) but holds its
# own H_b and BLAS buffers. Measured at the cap (co605, --population 64 --evaluations 1280,
# 2 cores): 64 processes, 700 MB peak PSS together (about 9 MB a worker), 18.8 s against 11.0 s
# on one process: more processes than cores only queue. 5000 (issue 26) forked until the OOM
# killer fired.
MAX_PROCESSES = 64

# Row evaluations of a search: its evaluation budget x the rows of H_b each evaluation builds
# and scores (the cost of one evaluation grows with those rows). Measured on one process
# (co605): 0.90 us a row evaluation at the default 4500 rows (3015 evaluations, 12.2 s) and
# 0.80 us at 45 000 rows (300 evaluations, 10.9 s); so a run at the limit takes about 30 min on
# one process (15 min on the default two): 444 444 evaluations at the default rows, 1400x the
# paper's 315. --evaluations 1e9 would have taken about 40 days.
MAX_ROW_EVALUATIONS = 2_000_000_000

# Rows evaluated and formatted at once: a long file is written in bounded memory. The default
# run's files (750 rows) are one chunk, so their bytes are those of an unchunked evaluation.
CHUNK_ROWS = 100_000

# An upper estimate of one value written with '%.17g' and its separator:
# '-1.2345678901234567e-05,' is 24 characters.
BYTES_PER_VALUE = 24


def count(value: float) -> str:
    """A size as a whole number (huge ones in scientific notation)."""
    return f"{value:.0f}" if value < 1e15 else f"{value:.3g}"


def human_bytes(size: float) -> str:
    """'about 190 GB' style (decimal units)."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if size < 1000 or unit == "PB":
            return f"{size:.3g} {unit}" if unit != "B" else f"{size:.0f} B"
        size /= 1000
    raise AssertionError("unreachable")  # pragma: no cover


def steps(period: float, step: float) -> float:
    """period / step as a float (no rounding, no overflow to an integer), for budgets only."""
    return period / step if step > 0 and math.isfinite(period / step) else math.inf


def table_bytes(rows: float, columns: int) -> float:
    """Estimated size of a CSV table of ``rows`` x ``columns`` values [bytes]."""
    return rows * columns * BYTES_PER_VALUE


def check_rows(cause: str, rows: float, what: str, limit: int, size: float | None = None) -> None:
    """Refuse ``rows`` rows of a table above ``limit``.

    Args:
        cause: the options responsible, with their values ('--output-period 1e-08 s').
        what: the table ('trajectory.csv'), with any detail ('H_b (... samples x ...)').
        size: the table's estimated size [bytes], quoted when given.

    Raises:
        SettingsError: ``rows`` is above ``limit``.
    """
    if not rows <= limit:
        about = f" (about {human_bytes(size)})" if size is not None else ""
        raise SettingsError(
            f"{cause} gives {count(rows)} rows of {what}{about}; the limit is {limit} rows"
        )


def check_total_bytes(size: float, what: str = "the output files") -> None:
    """Refuse output files (``what``) estimated above MAX_OUTPUT_BYTES together.

    Raises:
        SettingsError: the estimate is above the limit.
    """
    if not size <= MAX_OUTPUT_BYTES:
        raise SettingsError(
            f"{what} would take about {human_bytes(size)} together; the limit is "
            f"{human_bytes(MAX_OUTPUT_BYTES)}"
        )


def check_population(population: int) -> None:
    """Refuse a TLBO population above MAX_POPULATION.

    Raises:
        SettingsError: the population is above the limit.
    """
    if population > MAX_POPULATION:
        raise SettingsError(
            f"--population {population} gives {population} candidates per phase; "
            f"the limit is {MAX_POPULATION}"
        )


def check_processes(processes: int | None, option: str = "--processes") -> None:
    """Refuse fewer than 1 or more than MAX_PROCESSES processes (None: the default).

    Raises:
        SettingsError: out of range.
    """
    if processes is None:
        return
    if processes < 1:
        raise SettingsError(f"{option} must be at least 1, got {processes}")
    if processes > MAX_PROCESSES:
        raise SettingsError(f"{option} {processes} is above the limit of {MAX_PROCESSES} processes")


def check_evaluations(evaluations: int, hb_rows: float, cause: str) -> None:
    """Refuse a search of more than MAX_ROW_EVALUATIONS (evaluations x rows of H_b).

    Args:
        evaluations: the search's budget.
        hb_rows: rows of H_b (samples x moving joints) each evaluation builds.
        cause: the options that set the budget, with their values.

    Raises:
        SettingsError: above the limit.
    """
    work = evaluations * hb_rows
    if not work <= MAX_ROW_EVALUATIONS:
        most = int(MAX_ROW_EVALUATIONS // hb_rows)
        raise SettingsError(
            f"{cause} means {evaluations} evaluations of {count(hb_rows)} rows of H_b each "
            f"({count(work)} row evaluations); the limit is {MAX_ROW_EVALUATIONS}, "
            f"{most} evaluations at these rows"
        )


def check_log_rows(rate: float, periods: int, period: float, columns: int) -> None:
    """The rows of a simulated log (``rate`` [Hz] over ``periods`` of ``period`` [s]).

    Raises:
        SettingsError: above MAX_LOG_ROWS.
    """
    rows = steps(period * periods, 1.0 / rate) if rate > 0 else 0.0
    check_rows(
        f"--rate {rate:g} Hz over {periods} period{'s' if periods != 1 else ''} of {period:g} s",
        rows,
        "the log",
        MAX_LOG_ROWS,
        table_bytes(rows, columns),
    )


# What a write refused for want of room reports: the disk full, a quota, the file size limit.
NO_ROOM = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def room_left(folder: Path) -> str:
    """Why a write into ``folder`` may have run out of room: the file size limit (``ulimit
    -f``) if one is set, else the free space of its file system ('' if neither is known)."""
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit != resource.RLIM_INFINITY:
        return f"the file size limit (ulimit -f) is {human_bytes(limit)}"
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return ""
    return f"{human_bytes(free)} free on its file system"


def write_failure(exc: OSError, folder: Path) -> str:
    """The reason of a failed write for a message: the system's, and for a write refused for
    want of room (:data:`NO_ROOM`) what room there is (:func:`room_left`)."""
    reason = exc.strerror or str(exc)
    room = room_left(folder) if exc.errno in NO_ROOM else ""
    return f"{reason}; {room}" if room else reason
