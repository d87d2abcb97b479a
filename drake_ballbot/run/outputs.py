"""What a run writes into its folder: summary.json, log.npz, replay.html,
the plots, and the record to rerun it: scenario.yaml (the scenario as it
ran, scenario/writing.py) and run.json (provenance.run_record).  One writer
for `ballbot run` and for the cases of a sweep, so that a sweep case looks
exactly like a single run (with --keep-logs: every file)."""

import json

import numpy as np

from drake_ballbot.run.provenance import run_record, run_record_text
from drake_ballbot.scenario.writing import write_scenario

RUN_RECORD = "run.json"


def write_summary(summary, path):
    """summary.json: the flat summary object, indented, one key a line."""
    path.write_text(json.dumps(summary, indent=2) + "\n")


def write_record(result, out, start):
    """scenario.yaml (and a waypoints file it names) and run.json, the
    latter last: its wall time covers everything written before it.
    `start`: the run's provenance.RunStart."""
    write_scenario(result.scenario, out)
    (out / RUN_RECORD).write_text(run_record_text(
        run_record(start, result.scenario)))


def write_outputs(result, out, meshcat, start=None):
    """Writes a RunResult into the folder `out` (which must exist); with
    `start` (a provenance.RunStart) also its record, last."""
    from drake_ballbot.run.plots import write_plots
    from drake_ballbot.run.viz import write_replay
    write_summary(result.summary, out / "summary.json")
    arrays = {"time": result.log["time"]}
    for name, data in result.log.items():
        if name == "time":
            continue
        arrays[name] = data
        arrays[f"{name}__names"] = np.array(result.labels[name])
    np.savez_compressed(out / "log.npz", **arrays)
    if meshcat is not None and result.scenario.output.replay:
        write_replay(meshcat, out / "replay.html", result.scenario,
                     fem_surface=result.fem_surface)
    if result.scenario.output.plots:
        write_plots(result, out)
    if start is not None:
        write_record(result, out, start)
