"""The paper's own figures for each benchmark scenario, to read beside ours (``--paper``).

Copied from the paper's tables (source named per scenario); "-" where the paper gives no
figure. The paper judges success on the sampled constraints fmincon sees (its "succ.rate"),
so its success rate sits beside our sampled one. Table III's "cond.num" is the maximum over
all 30 runs, feasible or not; Tables XI and XIV give cond statistics over feasible runs only.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperFigures:
    """One of the paper's comparison tables, reduced to the rows our table has.

    Attributes:
        source: the table, e.g. 'Table XI'.
        runs: the paper's independent runs per method.
        rows: our row name -> the paper's figure for ours, A1, A2, B1, B2, C1, C2 (text as
            printed; rates in [%], times in [s]).
    """

    source: str
    runs: int
    rows: dict[str, tuple[str, ...]]


_NONE = ("-",) * 6
PAPER = {
    "single-step": PaperFigures(
        "Table III",
        30,
        {
            "succ.rate (sampled) [%]": ("100", "0", "0", "0", "0", "0", "0"),
            "func.eval max": ("6", "55", "55", "49", "49", "55", "55"),
            "opti.cost max (CPU) [s]": ("7", "49", "49", "47", "45", "48", "48"),
            "max.cond (all runs)": (
                "169.79",
                "515.86",
                "451.46",
                "949.32",
                "1335.87",
                "574.24",
                "515.82",
            ),
        },
    ),
    "multistep": PaperFigures(
        "Table XI",
        20,
        {
            "succ.rate (sampled) [%]": ("100", "80", "65", "25", "55", "85", "55"),
            "opti.cost max (CPU) [s]": ("224", "2172", "2189", "1896", "1811", "1937", "1952"),
            "max.cond": ("71.08", "176.74", "77.29", "214.04", "196.01", "220.44", "1.6e6"),
            "min.cond": ("54.34", "107.37", "54.77", "73.98", "110.39", "73.59", "243.83"),
        },
    ),
    "payload-1s": PaperFigures(
        "Table XIV (1 s)",
        20,
        {
            "succ.rate (sampled) [%]": ("100", "0", "0", "0", "0", "0", "0"),
            "max.cond": ("5.11", *_NONE),
            "mean.cond": ("4.48", *_NONE),
        },
    ),
    "payload-5s": PaperFigures(
        "Table XIV (5 s)",
        20,
        {
            "succ.rate (sampled) [%]": ("100", "0", "0", "0", "0", "0", "0"),
            "max.cond": ("4.51", *_NONE),
            "mean.cond": ("4.22", *_NONE),
        },
    ),
    "payload-20s": PaperFigures(
        "Table XIV (20 s)",
        20,
        {
            "succ.rate (sampled) [%]": ("100", "40", "25", "0", "0", "75", "95"),
            "max.cond": ("3.99", "9.78", "4.37", "-", "-", "12.92", "23323"),
            "mean.cond": ("3.81", "8.10", "3.93", "-", "-", "8.06", "1640"),
        },
    ),
}
# The wall-clock variant of the 20 s scenario is the same table.
PAPER["payload-20s-wall"] = PAPER["payload-20s"]
METHOD_ORDER = ("ours", "A1", "A2", "B1", "B2", "C1", "C2")


def paper_cell(scenario: str, row: str, method: str) -> str | None:
    """The paper's figure for one cell of our table, or None (no such table or row)."""
    figures = PAPER.get(scenario)
    if figures is None or row not in figures.rows or method not in METHOD_ORDER:
        return None
    return figures.rows[row][METHOD_ORDER.index(method)]


def paper_note(scenario: str) -> str:
    """What the 'ours / paper' cells compare, or '' for a scenario the paper has no table of."""
    figures = PAPER.get(scenario)
    if figures is None:
        return ""
    return (
        f"Cells 'ours / paper': the paper's {figures.source} ({figures.runs} runs, MATLAB "
        "fmincon; its success rate is judged at the samples, like our sampled one)."
    )
