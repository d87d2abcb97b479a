"""A sweep's files: results.csv (a row per case), sweep.json (the
definition, the provenance, the success rate of a sample) and each case's
summary.json, written atomically so that an interruption loses no finished
case."""

import csv
import io
import json
import math
from pathlib import Path

from drake_ballbot.run import provenance as provenance_module

WILSON_Z = 1.959964       # 95 % two-sided


def case_row(case_id, values, summary, error=""):
    return {"case": case_id, **values, **summary,
            "status": "error" if error else "ok", "error": error}


def one_line(error):
    text = str(error).strip().splitlines()
    name = type(error).__name__
    return f"{name}: {text[0]}" if text else name


def write_atomic(path, text):
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    partial.replace(path)


def read_summary(folder):
    """A finished case's summary, or None (no summary.json, or a damaged
    one, which is then run again)."""
    try:
        return json.loads((Path(folder) / "summary.json").read_text())
    except (OSError, ValueError):
        return None


# --------------------------------------------------------------------------
# results.csv and sweep.json.


def results_columns(keys, rows):
    """case, the swept keys, every summary key (metrics.SUMMARY_KEYS first,
    then any other a summary has), status, error."""
    from drake_ballbot.run.metrics import SUMMARY_KEYS
    fixed = {"case", "status", "error", *keys}
    summary_keys = list(SUMMARY_KEYS)
    for row in rows:
        summary_keys += [k for k in row if k not in fixed
                         and k not in summary_keys]
    return ["case", *keys, *summary_keys, "status", "error"]


def _csv_value(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return value


def write_results_csv(path, keys, rows):
    """Writes results.csv whole (through a temporary file, so that a reader
    or an interruption never sees half a file)."""
    columns = results_columns(keys, rows)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({c: _csv_value(row.get(c)) for c in columns})
    write_atomic(Path(path), text.getvalue())


def read_results_csv(path):
    """results.csv back as a list of dicts of strings."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def succeeded(row):
    """A run that stayed up: on the ball (summary `on_ball`), on flat ground
    not fallen.  None for a case that ended in an error."""
    if row.get("status") != "ok":
        return None
    if row.get("on_ball") is not None:
        return bool(row["on_ball"])
    return not row.get("fell", False)


def wilson_interval(successes, n, z=WILSON_Z):
    """The Wilson score interval [low, high] of a binomial proportion (95 %
    by default); good also near 0 and 1 and for small n, unlike p +- z se."""
    if n == 0:
        return None
    p = successes / n
    denominator = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denominator
    return [max(0.0, centre - half), min(1.0, centre + half)]


def success_figures(rows):
    """success_rate and its Wilson interval over the cases that ran (error
    rows are not runs and are left out)."""
    outcomes = [s for s in map(succeeded, rows) if s is not None]
    n, k = len(outcomes), sum(outcomes)
    return {"success_runs": n, "successes": k,
            "success_rate": k / n if n else None,
            "success_interval": wilson_interval(k, n)}


def versions():
    """Versions of what produced the results (drake_ballbot.run.provenance)."""
    return provenance_module.versions()


def git_commit():
    """(commit, dirty) of the checkout the package runs from, or (None,
    None) outside a git checkout (drake_ballbot.run.provenance)."""
    return provenance_module.git_commit()


def provenance():
    """Versions, git commit and date, as sweep.json and the report record
    them."""
    commit, dirty = git_commit()
    return {"versions": versions(), "git_commit": commit,
            "git_dirty": dirty, "date": provenance_module.now()}


def write_sweep_json(sweep, wall_time, rows):
    """sweep.json: the definition, the provenance and, once finished, the
    counts (and for --sample the success rate with its Wilson interval)."""
    rows = list(rows)
    data = {"scenario": str(sweep.scenario), "set": sweep.base,
            **sweep.definition, "keys": sweep.keys,
            "duration": sweep.duration, "keep_logs": sweep.keep_logs,
            "cases": len(sweep.cases),
            "finished": sum(r["status"] == "ok" for r in rows),
            "errors": sum(r["status"] == "error" for r in rows),
            "wall_time_s": None if wall_time is None else round(wall_time,
                                                                 3),
            **provenance()}
    if sweep.definition.get("mode") == "sample":
        data.update(success_figures(rows))
    write_atomic(sweep.output / "sweep.json",
                  json.dumps(data, indent=2) + "\n")
    return data
