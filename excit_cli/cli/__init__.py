"""The ``excit`` command line: one module per command, :mod:`excit_cli.cli.options` (every
option declared once), :mod:`excit_cli.cli.console` (what the commands share) and
:mod:`excit_cli.cli.app` (the Typer app and ``main``)."""
