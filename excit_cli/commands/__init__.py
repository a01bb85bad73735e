"""One module per ``excit`` subcommand: typed request -> ``run_<command>`` -> outcome."""
