"""``python -m excit_cli`` and the ``excit`` console script: the command-line interface.

A command that will draw figures has its plot process started first, before the command
line's own imports (Typer, rich) and parsing, which then overlap matplotlib's import as the
command's work does (:mod:`excit_cli.plots.process`).
"""

from __future__ import annotations

import sys


def main() -> None:
    """Start the plot process a drawing command needs, then run the command line.

    A Ctrl-C during the imports (a second or so, before the command line's own handlers are
    installed) ends in one line and exit 130, as one during the run does: nothing was written.
    """
    try:
        from excit_cli.plots.process import start_early

        start_early(sys.argv[1:])
        from excit_cli.cli.app import main as command_line
    except KeyboardInterrupt:
        from excit_cli.signals_held import EXIT_INTERRUPTED

        sys.stderr.write("excit: interrupted while starting; nothing was written\n")
        sys.exit(EXIT_INTERRUPTED)
    command_line()


if __name__ == "__main__":
    main()
