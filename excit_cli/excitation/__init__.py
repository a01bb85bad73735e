"""Excitation optimisation: the problem, criteria, the registered optimisers, worker processes."""
