"""Tools for developers, not for users: the speed benchmarks behind ``make bench``."""
