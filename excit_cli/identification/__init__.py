"""Identification from robot logs (read by :mod:`excit_cli.formats`): preprocessing, estimators
and the LMI."""
