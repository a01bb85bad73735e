"""`python -m excit_cli` runs the command-line interface."""

from excit_cli.cli import main

main()
