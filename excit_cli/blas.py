"""One BLAS thread while the search runs.

The products of the objective are small (52 x 750 blocks, 6 x 6 placements): OpenBLAS's threads
only spin-wait on them, and with two processes evaluating at once
(excit_cli.excitation.parallel) its threads oversubscribe the cores; measured on the 2-core
machine, one thread per process made one process about 20% faster and two processes about 1.9x
faster than one instead of slower. OpenBLAS reads OPENBLAS_NUM_THREADS only when it loads, so
the count is set through the libraries this process has loaded (numpy's and scipy's), and put
back afterwards.
"""

from __future__ import annotations

import ctypes
import functools
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

_SUFFIXES = ("64_", "")
_PREFIXES = ("scipy_openblas", "openblas")


def _loaded_openblas() -> list[tuple[Any, Any]]:
    """(set, get) thread-count functions of every OpenBLAS loaded here (Linux only)."""
    # looked up again once scipy's own OpenBLAS is loaded (an optimize run loads numpy's only)
    return _openblas_controls("scipy.linalg" in sys.modules)


@functools.cache
def _openblas_controls(scipy_loaded: bool) -> list[tuple[Any, Any]]:
    """:func:`_loaded_openblas`, looked up once per set of loaded libraries."""
    maps = Path("/proc/self/maps")
    if not maps.exists():
        return []
    paths = sorted(
        {line.split()[-1] for line in maps.read_text().splitlines() if "openblas" in line.lower()}
    )
    controls = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in _PREFIXES:
            for suffix in _SUFFIXES:
                setter = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                getter = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                if setter is not None and getter is not None:
                    getter.restype = ctypes.c_int
                    controls.append((setter, getter))
                    break
            else:
                continue
            break
    return controls


@contextmanager
def one_blas_thread(with_scipy: bool = False) -> Iterator[None]:
    """Run the block with one OpenBLAS thread; the previous counts are restored after.

    Args:
        with_scipy: load scipy's OpenBLAS first. A block that loads it on the way (a baseline's
            solver, an identification) would otherwise run it at its default count, so the
            first such run in a process would get other last bits than the next (a long SLSQP
            run then ends elsewhere: multistep A1 seed 1 at 800 evaluations, cond 169.2 vs
            81.3).
    """
    if with_scipy:
        import scipy.linalg  # noqa: F401
    controls = _loaded_openblas()
    before = [getter() for _, getter in controls]
    for setter, _ in controls:
        setter(ctypes.c_int(1))
    try:
        yield
    finally:
        for (setter, _), count in zip(controls, before, strict=True):
            setter(ctypes.c_int(count))
