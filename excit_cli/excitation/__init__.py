"""Excitation optimisation: the problem (build / solve), criteria, TLBO and its worker processes."""
