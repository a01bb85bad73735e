"""excit: feasible-by-construction excitation trajectories and robot dynamic identification."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("excit")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
