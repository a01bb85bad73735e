"""excit: feasible-by-construction excitation trajectories and robot dynamic identification."""

from __future__ import annotations

__all__ = ["__version__"]

# Nothing imported here (not even typing, 15 ms): the console script imports this package
# before excit_cli.__main__ can take a Ctrl-C as one line (exit 130) instead of a traceback.
_known: list[str] = []


def _version() -> str:
    # importlib.metadata costs tens of ms: read only when the version is asked for
    from importlib.metadata import PackageNotFoundError, version

    if not _known:
        try:
            _known.append(version("excit"))
        except PackageNotFoundError:  # running from a source tree that was never installed
            _known.append("0.0.0+unknown")
    return _known[0]


def __getattr__(name: str) -> str:
    if name == "__version__":
        return _version()
    raise AttributeError(f"module 'excit_cli' has no attribute {name!r}")
