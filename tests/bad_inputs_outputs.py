"""Bad inputs of sizes and output folders (issue 11, items 3 and 4): same tuple format as
tests/bad_inputs.py. Each size is refused before any work starts, with the size and the limit."""

from __future__ import annotations

SIMULATE = ["simulate", "--coefficients", "{tmp}/c.yaml", "--out", "{out}/s.csv"]

OUTPUTS_CASES = [
    (
        "period-long-hb-rows",
        {},
        ["optimize", "--period", "3600"],
        "error: --sample-period 0.008 s over a period of 3600 s gives 2700000 rows of H_b "
        "(450000 samples x 6 moving joints); the limit is 500000 rows",
    ),
    (
        "sample-period-tiny",
        {},
        ["optimize", "--sample-period", "1e-9"],
        "error: --sample-period 1e-09 s over a period of 6 s gives 36000000000 rows of H_b "
        "(6000000000 samples x 6 moving joints); the limit is 500000 rows",
    ),
    (
        "output-period-tiny",
        {},
        ["optimize", "--output-period", "1e-8"],
        "error: --output-period 1e-08 s over 1 cycle of 6 s gives 600000000 rows of "
        "trajectory.csv (about 274 GB); the limit is 10000000 rows",
    ),
    (
        "cycles-huge",
        {},
        ["optimize", "--cycles", "1000000000"],
        "error: --output-period 0.008 s over 1000000000 cycles of 6 s gives 750000000000 rows "
        "of trajectory.csv (about 342 TB); the limit is 10000000 rows",
    ),
    (
        "dry-run-scale-huge",
        {},
        ["optimize", "--dry-run-scale", "1e9"],
        "error: --dry-run-scale 1e+09 gives 750000000000 rows of dry_run.csv (about 342 TB); "
        "the limit is 10000000 rows",
    ),
    (
        "output-set-too-big",
        {},
        [
            "optimize",
            "--robot",
            "panda",
            "--output-period",
            "0.001",
            "--cycles",
            "1666",
            "--dry-run-scale",
            "1666",
        ],
        "error: trajectory.csv and dry_run.csv would take about 13.4 GB together; the limit is "
        "10 GB",
    ),
    (
        "population-huge",
        {},
        ["optimize", "--population", "1000000"],
        "error: --population 1000000 gives 1000000 candidates per phase; the limit is 10000",
    ),
    (
        "simulate-rate-huge",
        {},
        [*SIMULATE, "--rate", "100000"],
        "error: --rate 100000 Hz over 5 periods of 6 s gives 3000000 rows of the log "
        "(about 936 MB); the limit is 2000000 rows",
    ),
    (
        "simulate-periods-huge",
        {},
        [*SIMULATE, "--periods", "1000000000"],
        "error: --rate 1000 Hz over 1000000000 periods of 6 s gives 6000000000000 rows of the "
        "log (about 1.87 PB); the limit is 2000000 rows",
    ),
    (
        "benchmark-output-dir-unwritable",
        {"file.txt": "x"},
        ["benchmark", "--quick", "--out", "{tmp}/file.txt/out"],
        "error: {tmp}/file.txt/out: cannot write the output directory (Not a directory)",
    ),
]
