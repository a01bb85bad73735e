"""Output files and folders, reports, run records, cell configs, limits and calibration files."""
