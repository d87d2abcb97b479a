"""Synthetic report results whose every number is chosen by the test: the
report's `Runs` over rows built from plain dicts, without running anything.

    runs = synthetic_runs(tmp_path, {
        "circle": [{"controller.kind": "proposed", "on_ball": True,
                    "contact_force_mse_n2": 26.2, "log": {...}}, ...],
        "line": [{"ball_position_rmse_m": 0.12}],
    })
    tables = report_tables(runs)

Each experiment name is one of the report's (report_set.EXPERIMENTS) or
one given in `definitions`.  A row dict holds the experiment's swept keys
(its grid's, e.g. controller.kind), any summary keys (the others of
metrics.SUMMARY_KEYS are None) and optionally `status` ("error" with an
`error` message), `log` (the arrays of a log.npz; the case folder then
gets log.npz and summary.json, so that Runs.run loads a figures.Run as
for a real case) and `case` (an id; default "<index>-synthetic").  Rows
are made as the sweep makes them (sweep_results.case_row): {case, swept
values, summary, status, error}.
A run that stayed up needs `on_ball` True (or `fell` False off the ball):
a row says nothing of it unless told.
"""

import json
from pathlib import Path

import numpy as np

from drake_ballbot.experiments.report_set import EXPERIMENTS
from drake_ballbot.experiments.report_tables import Runs
from drake_ballbot.experiments.sweep_cases import Sweep
from drake_ballbot.experiments.sweep_engine import SweepResult
from drake_ballbot.experiments.sweep_results import case_row
from drake_ballbot.run.metrics import SUMMARY_KEYS

from conftest import DIAGRAMS

ROW_FIELDS = ("status", "error", "log", "case")


def known_experiments():
    """{name: Experiment} of every experiment the report can run."""
    return {e.name: e for e in EXPERIMENTS}


def synthetic_sweep(experiment, output, duration=None, keys=None):
    """The Sweep of `experiment` writing to `output`, its keys those of
    its grid (or `keys`), its definition as the report records it
    (report._definition), its duration the full report's (or
    `duration`)."""
    duration = experiment.duration if duration is None else duration
    grid = dict(experiment.grid or {})
    definition = {"mode": "grid", "experiment": experiment.name,
                  "ladder": experiment.ladder, "grid": grid}
    keys = list(grid) if keys is None else list(keys)
    return Sweep(scenario=DIAGRAMS / f"{experiment.scenario}.yaml",
                 base=experiment.base(), keys=keys, cases=[],
                 duration=duration, output=Path(output),
                 keep_logs=experiment.keep_logs, definition=definition,
                 case_duration=duration, ladder=experiment.ladder)


def synthetic_row(sweep, index, spec):
    """A results row (sweep_results.case_row) from a dict: the sweep's keys
    are the swept values, ROW_FIELDS as described above, the rest
    summary keys.  Writes the case's log.npz and summary.json when the
    dict has a `log`."""
    spec = dict(spec)
    unknown = set(spec) - set(SUMMARY_KEYS) - set(sweep.keys) - set(
        ROW_FIELDS)
    if unknown:
        raise KeyError(f"not a swept or summary key: {sorted(unknown)}")
    case = spec.pop("case", f"{index:03d}-synthetic")
    status = spec.pop("status", "ok")
    error = spec.pop("error", "synthetic error" if status == "error"
                     else "")
    log = spec.pop("log", None)
    values = {k: spec.pop(k) for k in sweep.keys if k in spec}
    summary = dict.fromkeys(SUMMARY_KEYS)
    summary.update(spec)
    row = case_row(case, values, summary, error)
    if log is not None:
        folder = sweep.output / "cases" / case
        folder.mkdir(parents=True, exist_ok=True)
        np.savez(folder / "log.npz", **log)
        (folder / "summary.json").write_text(json.dumps(summary))
    return row


def synthetic_runs(folder, rows, *, definitions=None, durations=None,
                   keys=None):
    """The report's Runs over `rows` ({experiment name: [row dict]}),
    case folders under `folder`/runs/<name>/.

    Args:
        definitions: {name: Experiment} for experiments the report does
            not have yet (added to, or replacing, the known ones).
        durations: {name: seconds} instead of an experiment's full-report
            duration.
        keys: {name: [swept key]} instead of an experiment's grid keys.
    """
    experiments = {**known_experiments(), **(definitions or {})}
    durations, keys = durations or {}, keys or {}
    results = {}
    for name, specs in rows.items():
        sweep = synthetic_sweep(experiments[name],
                                Path(folder) / "runs" / name,
                                durations.get(name), keys.get(name))
        made = [synthetic_row(sweep, i, s) for i, s in enumerate(specs)]
        results[name] = SweepResult(sweep=sweep, rows=made, skipped=0,
                                    wall_time=0.0)
    return Runs(results, experiments)


def table_cells(table):
    """{first cell: {column header: cell}} of a report Table whose first
    cells name its rows (not the runs table's)."""
    return {row[0]: dict(zip(table.header, row)) for row in table.rows}
