"""Real-data benchmark (issue 23): excit against plain least squares and the data's authors.

Each public data set of :mod:`excit_cli.benchmarks.real_data_sets` is read from a local copy of
its authors' repository (``--source``: a bare git directory or a checkout; a folder of such
copies is searched two levels deep), converted into excit log CSVs in ``--cache`` (outside the
project), identified by ``excit identify`` with the options a user would give plus
``--identify-args``, and scored on the authors' own split:

- excit: the validation eps_r excit reports, and the same model rescored on *every* sample of
  the validation log (no row left out), with the RMS residual per joint [N m];
- plain least squares (numpy lstsq) on excit's base regressor over every processed row of the
  identification logs, without and with one constant torque offset column per joint;
- the authors' published figure, and their metric computed on our prediction (scored as they
  score).

    python -m excit_cli.benchmarks.real_data --source /path/to/copies --out real-out \
        [--only kuka-lwr4,panda-fit] [--identify-args "--prior-weight 1e-2"] [--diagnose]

Prints one table per case and writes ``real-out/results.json`` (schema excit.real-data/1,
fractions, N m). Without a copy of a data set it says which repository to clone and skips it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
from pathlib import Path
from typing import Any

import numpy as np

from excit_cli.benchmarks.real_data_fits import Metric, Scored, least_squares_scores, score
from excit_cli.benchmarks.real_data_sets import DATA_SETS, Case, DataSet, DataSetError, Source
from excit_cli.commands.identify import IdentifyRequest, run_identify
from excit_cli.commands.identify_inputs import (
    Inputs,
    load_inputs,
    process_read,
    read_checked,
    smoothed_log,
)
from excit_cli.commands.reading import ReadingOptions, RunSetup
from excit_cli.errors import ExcitError, SettingsError
from excit_cli.files.outputs import finite_or_none
from excit_cli.identification.estimators import BodyIdentification, identify_body
from excit_cli.identification.friction import coulomb_smoothing
from excit_cli.identification.preprocess import ProcessedData, process_nonperiodic

# Option names of `excit identify` whose IdentifyRequest field is named otherwise.
ALIASES = {"decimate": "decimation", "unloaded-log": "unloaded_logs", "no-plots": "plots"}


def request_from_args(argv: list[str]) -> IdentifyRequest:
    """An IdentifyRequest from `excit identify` arguments (logs first, then options).

    Options map onto the request's fields by name (``--prior-weight`` -> prior_weight,
    ``--no-X`` -> X = False), so options added to identify later work here unchanged.
    """
    reading = {f.name: str(f.type) for f in dataclasses.fields(ReadingOptions)}
    setup = {f.name: str(f.type) for f in dataclasses.fields(RunSetup)}
    fields = {f.name: str(f.type) for f in dataclasses.fields(IdentifyRequest)} | reading | setup
    del fields["reading"], fields["setup"]
    values: dict[str, Any] = {"logs": []}
    i = 0
    while i < len(argv):
        word = argv[i]
        if not word.startswith("--"):
            values["logs"].append(Path(word))
            i += 1
            continue
        key = word[2:]
        name = ALIASES.get(key, key.replace("-", "_"))
        negated = key.startswith("no-") and name not in fields
        if negated:
            name = key[3:].replace("-", "_")
        if name not in fields:
            raise SettingsError(
                f"--identify-args: unknown identify option {word}; valid: "
                + ", ".join(sorted("--" + f.replace("_", "-") for f in fields))
            )
        kind = fields[name]
        if kind in ("bool", "bool | None"):
            values[name] = not (negated or key == "no-plots")
            i += 1
            continue
        if i + 1 >= len(argv):
            raise SettingsError(f"--identify-args: {word} needs a value")
        values[name] = _typed(kind, argv[i + 1], values.get(name))
        i += 2
    values["logs"] = tuple(values["logs"])
    options = ReadingOptions(**{k: values.pop(k) for k in reading if k in values})
    run = RunSetup(**{k: values.pop(k) for k in setup if k in values})
    return IdentifyRequest(**values, reading=options, setup=run)


def _typed(kind: str, text: str, before: Any) -> Any:
    if kind.startswith("tuple[Path"):
        return (*(before or ()), Path(text))
    if "Path" in kind:
        return Path(text)
    if "float" in kind:
        return float(text)
    if "int" in kind:
        return int(text)
    return text


def find_sources(paths: list[Path]) -> dict[str, Source]:
    """Data set name -> the first local copy holding its marker file (searched 2 levels down)."""
    found: dict[str, Source] = {}
    candidates: list[Path] = []
    for path in paths:
        if not path.is_dir():
            raise SettingsError(f"--source {path}: not a folder")
        candidates += [path, *sorted(p for p in path.glob("*") if p.is_dir())]
        candidates += sorted(p for p in path.glob("*/*") if p.is_dir())
    for candidate in candidates:
        source = Source.at(candidate)
        for data_set in DATA_SETS:
            if data_set.name not in found and source.has(data_set.marker):
                found[data_set.name] = source
    return found


def processed(path: Path, request: IdentifyRequest, inputs: Inputs) -> ProcessedData:
    """A log processed as excit identify processes it, but keeping every row (no slow rows)."""
    log = read_checked(path, request, inputs, request.reading.start, request.reading.end)
    if request.reading.non_periodic:
        data = process_nonperiodic(
            log,
            request.reading.cutoff,
            request.reading.decimation,
            velocities=request.reading.velocities,
        )
    else:
        data = process_read(log, request, inputs)
    held = None if inputs.held is None else inputs.held.joints
    cutoff = 0.0 if data.cutoff is None else data.cutoff
    return coulomb_smoothing(log, data, inputs.period, inputs.harmonics, cutoff, held)[0]


def run_case(data_set: DataSet, case: Case, out: Path, extra: list[str], diagnose: bool) -> dict:
    """Identify one case with excit, fit the baselines, score everything on its validation log."""
    argv = [
        *(str(p) for p in case.logs),
        *case.robot_args,
        *case.args,
        "--validate",
        str(case.validate),
        "--out",
        str(out / case.name / "excit"),
        "--no-plots",
        *extra,
    ]
    request = request_from_args(argv)
    outcome = run_identify(request)
    assert outcome.body is not None, "the bench identifies body models"
    inputs = load_inputs(request)
    robot = inputs.robot
    ident = [processed(p, request, inputs) for p in request.logs]
    validation = processed(case.validate, request, inputs)
    excit = score(validation, outcome.body.predict(robot, validation), data_set.score)
    fast = [smoothed_log(p, request, inputs)[0] for p in request.logs] if diagnose else None
    baselines = least_squares_scores(
        robot, outcome.body, ident, validation, data_set.score, diagnose, fast
    )
    # the log's own torques low-passed as excit filters them: what filtering alone leaves
    floor = score(validation, validation.tau, data_set.score)
    rows = {"excit": excit, **baselines, "measured, low-passed": floor}
    if diagnose:
        ols = run_identify(
            dataclasses.replace(request, estimator="ols", out=out / case.name / "excit-ols")
        )
        assert ols.body is not None
        rows["excit ols"] = score(validation, ols.body.predict(robot, validation), data_set.score)
        rows["excit lmi + offset column"] = _lmi_with_offsets(
            request, inputs, outcome.body, fast, validation, data_set.score
        )
    checked, first = outcome.scores.validation, outcome.logs[0]
    return {
        "case": case.name,
        "data_set": data_set.name,
        "repo": data_set.repo,
        "license": data_set.license,
        "robot": data_set.robot,
        "split": case.split,
        "command": "excit identify " + shlex.join(argv),
        "joints": list(robot.joint_names),
        "excit_reported_validation_eps_r": (
            None if checked is None else finite_or_none(checked.eps_r)
        ),
        "excit_fit_eps_r": finite_or_none(outcome.scores.every_sample.eps_r),
        "preprocessing": {}
        if first.method != "non-periodic"
        else {
            "cutoff_hz": [d.cutoff for d in outcome.logs],
            "decimation": [d.decimation for d in outcome.logs],
        },
        "authors": {
            "figure": case.authors,
            "source": data_set.figure_source,
            "metric": data_set.metric,
        },
        "scores": {name: s.as_dict() for name, s in rows.items()},
    }


def _lmi_with_offsets(
    request: IdentifyRequest,
    inputs: Inputs,
    body: BodyIdentification,
    fast: list[ProcessedData] | None,
    validation: ProcessedData,
    metric: Metric,
) -> Scored:
    """excit's lmi on its own rows with the regressor's offset column on (DriveModel.offset).

    A preview of torque offsets in the body model (issue 23, item 1) on main's library.
    """
    assert fast is not None
    drives = dataclasses.replace(body.drives, offset=True)
    held = inputs.held
    fit = identify_body(
        inputs.robot, fast, "lmi", inputs.drive_values, drives, held, request.prior_weight
    )
    return score(validation, fit.predict(inputs.robot, validation), metric)


def _pct(x: float | None) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{100 * x:.2f} %"


def table(result: dict) -> str:
    """The case's results as plain text: one line per model, then the per-joint figures."""
    authors = result["authors"]
    lines = [
        f"== {result['case']}: {result['robot']}",
        f"   source {result['repo']} | license {result['license']}",
        f"   split: {result['split']}",
        f"   authors' figure: {_pct(authors['figure'])} ({authors['source']})",
        f"   their metric: {authors['metric']}",
        f"   excit's reported validation eps_r: {_pct(result['excit_reported_validation_eps_r'])}"
        f" (fit {_pct(result['excit_fit_eps_r'])}; {result['preprocessing']})",
        f"   {result['command']}",
        f"   {'model':<28} {'eps_r':>9} {'authors metric':>15} {'vs low-passed':>14}"
        "   RMS per joint [N m]",
    ]
    for name, s in result["scores"].items():
        rms = " ".join("-" if v is None else f"{v:.3f}" for v in s["rms_per_joint"])
        lines.append(
            f"   {name:<28} {_pct(s['eps_r']):>9} {_pct(s['authors_metric']):>15}"
            f" {_pct(s['eps_r_low_passed']):>14}   {rms}"
        )
    lines.append(f"   {'eps_r per joint':<28} " + " ".join(result["joints"]))
    for name, s in result["scores"].items():
        per_joint = ("-" if v is None else f"{100 * v:.2f}" for v in s["eps_r_per_joint"])
        lines.append(f"   {name:<28} " + " ".join(per_joint))
    for name, s in result["scores"].items():
        if s.get("offsets") is not None:
            lines.append(
                f"   {name + ' offsets [N m]':<28} " + " ".join(f"{v:+.3f}" for v in s["offsets"])
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--source",
        type=Path,
        action="append",
        default=[],
        help="a local copy (bare git dir or checkout), or a folder of them",
    )
    parser.add_argument("--out", type=Path, default=Path("real-data-out"))
    parser.add_argument(
        "--cache", type=Path, default=None, help="converted logs (default OUT/cache)"
    )
    parser.add_argument("--only", default=None, help="comma list of data sets or cases")
    parser.add_argument("--identify-args", default="", help="extra excit identify options")
    parser.add_argument(
        "--diagnose",
        action="store_true",
        help="also: excit ols, LS with slow rows dropped, asymmetric Coulomb",
    )
    args = parser.parse_args(argv)
    only = None if args.only is None else set(args.only.split(","))
    extra = shlex.split(args.identify_args)
    results: list[dict] = []
    try:
        request_from_args(["x.csv", *extra])  # refused before any work
        sources = find_sources(args.source)
        for data_set in DATA_SETS:
            if (
                only is not None
                and data_set.name not in only
                and not any(o.startswith(data_set.name) for o in only)
            ):
                continue
            if data_set.name not in sources:
                print(
                    f"skipped {data_set.name}: no local copy of {data_set.repo}; get it with "
                    f"`git clone https://github.com/{data_set.repo}` and pass --source DIR"
                )
                continue
            cache = (args.cache or args.out / "cache") / data_set.name
            cache.mkdir(parents=True, exist_ok=True)
            for case in data_set.convert(sources[data_set.name], cache):
                if only is not None and data_set.name not in only and case.name not in only:
                    continue
                result = run_case(data_set, case, args.out, extra, args.diagnose)
                results.append(result)
                print(table(result), flush=True)
    except (ExcitError, DataSetError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    args.out.mkdir(parents=True, exist_ok=True)
    doc = {"schema": "excit.real-data/1", "units": "eps_r: fraction; rms: N m", "cases": results}
    (args.out / "results.json").write_text(json.dumps(doc, indent=1, default=_jsonable) + "\n")
    return 0


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.floating | np.integer):
        return value.item()
    if isinstance(value, Scored):
        return value.as_dict()
    raise TypeError(type(value))


if __name__ == "__main__":
    sys.exit(main())
