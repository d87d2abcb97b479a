"""What a run writes into its folder: summary.json, log.npz, replay.html and
the plots.  One writer for `ballbot run` and for the cases of a sweep, so
that a sweep case kept with --keep-logs looks exactly like a single run."""

import json

import numpy as np


def write_summary(summary, path):
    """summary.json: the flat summary object, indented, one key a line."""
    path.write_text(json.dumps(summary, indent=2) + "\n")


def write_outputs(result, out, meshcat):
    """Writes a RunResult into the folder `out` (which must exist)."""
    from drake_ballbot.plots import write_plots
    from drake_ballbot.viz import write_replay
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
