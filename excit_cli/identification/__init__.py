"""Identification from robot logs: reading, preprocessing, estimators and the LMI."""
