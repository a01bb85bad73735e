"""Everything that measures excit, in one place.

- :mod:`~excit_cli.benchmarks.comparison`: ``excit benchmark``, the paper's comparison
  (Tables III, XI, XIV): ours against the fmincon-style baselines, judged alike.
- :mod:`~excit_cli.benchmarks.study` and :mod:`~excit_cli.benchmarks.coverage`: identification
  studies on simulated logs with a known truth (``make bench-coverage``).
- :mod:`~excit_cli.benchmarks.real_data`: excit on public real-robot data, scored as its
  authors score (``make bench-real``).
- :mod:`~excit_cli.benchmarks.speed`, :mod:`~excit_cli.benchmarks.startup`,
  :mod:`~excit_cli.benchmarks.memory`: speed and peak memory (``make bench``), as medians and
  ratios against a baseline measured in the same run.

None of it runs inside ``make test``'s timings; the tests check these tools on tiny inputs.
"""
