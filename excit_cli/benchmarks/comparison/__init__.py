"""The paper's comparison: the fmincon-style baselines and the benchmark tables."""
