"""excit's version: the installed distribution's, read from its metadata.

importlib.metadata costs tens of ms: ``excit_cli.__version__`` imports this module only when
the version is asked for, and the modules that write it import it themselves.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("excit")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"
