"""File formats and output folders: YAML reading, limits files, writers, size budgets, plots."""
