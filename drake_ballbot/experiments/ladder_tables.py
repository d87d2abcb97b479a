"""The ladder's tables (experiments/ladder.py), with the paired statistics
of experiments/paired.py, as report Tables (the report's page and
results.md render them):

    python -m drake_ballbot.experiments.ladder_tables [DIR]

prints them in markdown (DIR: docs/studies/ladder).  Each row of the
comparison tables is set against its reference on the same draws (the
paper's method for "paper + part", the proposed controller for
"proposed - part"), pooled over the three sets of draws (hold, circle,
light balls) for the share held and on the circle for the tracking; the
note under each table says each column's method and level.

A draw on which a row's part cannot act (the ball task on a ball that the
WBIC's mode leaves in reaction) is refused by the controller; it is taken
from the row without that part, which is the same run.
"""

import csv
import dataclasses as dc
import json
from pathlib import Path
import re
import sys

import numpy as np

from drake_ballbot.experiments import paired
from drake_ballbot.experiments.ladder import holds
from drake_ballbot.experiments.sweep_results import success_figures
from drake_ballbot.experiments.sweep_results import succeeded

SETS = ("hold", "circle", "light")
_REFUSED = re.compile(r"controller\.add: (\w+): adding it changes nothing")
DEFAULT_FOLDER = Path("docs") / "studies" / "ladder"


@dc.dataclass
class Table:
    """A table for both the HTML page and results.md (report_tables
    re-exports it)."""
    key: str
    title: str
    header: list
    rows: list
    note: str = ""


# --------------------------------------------------------------------------
# Reading the ladder's folders.


def _value(key, text):
    # A sweep writes booleans as true / false (sweep_results._csv_value).
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    if text == "" or key in ("case", "status", "error", "fall_reason",
                             "scenario"):
        return None if text == "" and key != "error" else text
    try:
        return float(text)
    except ValueError:
        return text


def read_rows(folder):
    """results.csv of a (row, set) sweep as dicts (numbers as floats,
    booleans as bools, empty as None), `draw` the case's index."""
    with open(Path(folder) / "results.csv", newline="") as f:
        rows = [{k: _value(k, v) for k, v in row.items()}
                for row in csv.DictReader(f)]
    for row in rows:
        row["draw"] = int(row["case"].split("-")[0])
    return rows


def entries(data):
    """{row label: {set: {"folder", "draws"}}} over every stage of
    ladder.json (a label is the same controller in every stage)."""
    out = {}
    for stage in ("paper_plus", "ours_minus", "weight"):
        out.update(data.get(stage, {}))
    for step in data.get("greedy", []):
        out.setdefault(step["row"], step["result"])
    return out


def load_row(output, label, known):
    """{set: [rows]} of a row's sweeps (the sets it ran), refused draws
    replaced by the run of the row without the refused part (`known`:
    entries())."""
    result = {}
    for name, entry in known[label].items():
        rows = read_rows(Path(output) / entry["folder"])
        for i, row in enumerate(rows):
            match = _REFUSED.search(row.get("error") or "")
            if row.get("status") != "error" or not match:
                continue
            fallback = label.replace(f" + {match.group(1)}", "")
            if name not in known.get(fallback, {}):
                continue
            same = [r for r in read_rows(
                Path(output) / known[fallback][name]["folder"])
                if r["draw"] == row["draw"]]
            if same:
                rows[i] = dict(same[0], substituted=True)
        result[name] = rows
    return result


def pooled_pairs(reference, row):
    """(reference draw, row draw) over the sets both ran, matched by set
    and draw index."""
    pairs = []
    for name in SETS:
        if name in reference and name in row:
            pairs += paired.paired(reference[name], row[name], ["draw"])
    return pairs


# --------------------------------------------------------------------------
# Cell texts.


def _signed(value, digits=2):
    """+0.12, -0.12, +∞ or -∞ (a fall against a held draw); "—"."""
    if value is None:
        return "—"
    if np.isinf(value):
        return "+∞" if value > 0 else "-∞"
    return f"{value:+.{digits}f}"


def _interval_text(estimate, low, high, digits=2, unit=""):
    """'+0.12 m (-0.05 to +0.30)'; the unit after a finite estimate."""
    if estimate is None:
        return "—"
    unit = unit if np.isfinite(estimate) else ""
    return (f"{_signed(estimate, digits)}{unit} ({_signed(low, digits)} to "
            f"{_signed(high, digits)})")


def p_text(adjusted, raw):
    """The Holm-adjusted p and the unadjusted one; "—" for no test."""
    if adjusted is None:
        return "—"
    return f"{adjusted:.2g} (unadjusted {raw:.2g})"


def held_difference_text(held):
    """Δ held with its interval and the discordant pairs: only this row
    held / only the reference held."""
    if held.estimate is None:
        return "—, 0 draws"
    counts = held.counts
    return (f"{_interval_text(held.estimate, held.low, held.high)}, "
            f"{counts.only_b} / {counts.only_a} discordant of {held.n}")


def ranked_text(rmse):
    """Δ position RMSE over every draw, with its worse / better counts."""
    if rmse.estimate is None:
        return "—, 0 draws"
    return (f"{_interval_text(rmse.estimate, rmse.low, rmse.high, 3, ' m')}"
            f", {rmse.worse} worse / {rmse.better} better of {rmse.n}")


def survivors_text(rmse):
    """Δ position RMSE over the draws both held, and how many."""
    if rmse.estimate is None:
        return "—, 0 draws"
    return (f"{_interval_text(rmse.estimate, rmse.low, rmse.high, 3, ' m')}"
            f", {rmse.n} draw{'s' if rmse.n != 1 else ''}")


def held_text(rows):
    """k/n held with the Wilson 95 % interval of that set alone."""
    held = success_figures(rows)
    if not held["success_runs"]:
        return "no run"
    low, high = held["success_interval"]
    return f"{held['successes']}/{held['success_runs']} ({low:.2f}–{high:.2f})"


def median_rmse(rows):
    values = sorted(r[paired.RMSE_KEY] for r in rows if succeeded(r)
                    and r.get(paired.RMSE_KEY) is not None)
    return float(np.median(values)) if values else None


def reading(held, held_p, rmse, rmse_p):
    """What the differences from the reference show: each read only when
    paired.shown (its Holm-adjusted p, at least MIN_PAIRS pairs, at least
    the practical threshold); the survivors' RMSE is never read."""
    said = []
    if paired.shown(held.estimate, held_p, held.n, paired.HELD_THRESHOLD):
        said.append("holds more draws" if held.estimate > 0
                    else "holds fewer draws")
    if paired.shown(rmse.estimate, rmse_p, rmse.n,
                    paired.RMSE_THRESHOLD_M):
        said.append("tracks worse" if rmse.estimate > 0 else "tracks better")
    if said:
        return "; ".join(said)
    if held.n < paired.MIN_PAIRS:
        return f"too few draws to read ({held.n} < {paired.MIN_PAIRS})"
    return "no difference shown"


# --------------------------------------------------------------------------
# The tables.

COMPARE_HEADER = [
    "row", "hold 10 s held (Wilson 95 %)", "circle 20 s held",
    "light balls 15 s held", "circle position RMSE, median of the held "
    "draws (m)", "Δ held vs the reference, every set (Newcombe, "
    "simultaneous level)", "its p (exact McNemar, Holm-adjusted)",
    "Δ circle position RMSE, every draw, a fall worst: median of pairs "
    "(sign-test interval)", "its p (sign test, Holm-adjusted)",
    "Δ circle position RMSE, draws both held (sign-test interval)",
    "reading", "overrides"]


def _overrides(label):
    """The `--set` overrides of a row label (ladder.Row's form)."""
    kind, *rest = re.split(r" (?=[+-] )", label)
    adds = [p[2:] for p in rest if p.startswith("+ ")]
    removes = [p[2:] for p in rest if p.startswith("- ")]
    out = [f"controller.kind={kind}"]
    if adds:
        out.append(f"controller.add=[{','.join(adds)}]")
    if removes:
        out.append(f"controller.ablate=[{','.join(removes)}]")
    return " ".join(out)


def compare_rows(reference_label, reference, rows_by_label):
    """The rows of COMPARE_HEADER, the reference first, and the table's
    simultaneous level and m: each other row is paired with the reference
    (pooled_pairs for the share held, the circle for the RMSE); intervals
    at paired.simultaneous_level(m), each column's p Holm-adjusted over
    the m rows."""
    labels = list(rows_by_label)
    pooled = [pooled_pairs(reference, rows_by_label[k]) for k in labels]
    circle = [paired.paired(reference.get("circle", []),
                            rows_by_label[k].get("circle", []), ["draw"])
              for k in labels]
    m = sum(bool(p) for p in pooled)
    level = paired.simultaneous_level(m)
    held = [paired.on_ball_difference(p, level) for p in pooled]
    ranked = [paired.ranked_rmse_difference(p, level=level) for p in circle]
    survivors = [paired.rmse_difference(p, level=level) for p in circle]
    held_p = paired.holm([h.p for h in held])
    ranked_p = paired.holm([r.p for r in ranked])

    def own(label, sets):
        median = median_rmse(sets.get("circle", []))
        return [label, *(held_text(sets.get(n, [])) for n in SETS),
                "—" if median is None else f"{median:.3f}"]

    out = [[*own(reference_label, reference), "reference", "—", "—", "—",
            "—", "—", _overrides(reference_label)]]
    for i, label in enumerate(labels):
        out.append([*own(label, rows_by_label[label]),
                    held_difference_text(held[i]),
                    p_text(held_p[i], held[i].p), ranked_text(ranked[i]),
                    p_text(ranked_p[i], ranked[i].p),
                    survivors_text(survivors[i]),
                    reading(held[i], held_p[i], ranked[i], ranked_p[i]),
                    _overrides(label)])
    return out, level, m


def compare_note(reference_label, level, m, stage):
    """Which method each column uses, its level and when it is read."""
    alpha = paired.ALPHA
    return (
        "The draws, the same for every row (experiments/ladder.py): hold "
        "10 s and circle 20 s on the same 20 balls (1–4 kg, R 0.7–1.2 m, "
        "μ 0.6–1.0, the robot ±5 cm off the apex, seed 1), and 10 light "
        "balls per mass (0.3 and 0.5 kg, R 0.5 m ± 10 %, μ 0.6–1.0, ±5 cm, "
        "seed 2) held 15 s. Held: k of n, with the Wilson score 95 % "
        "interval of that set alone. Δ held: this row's share of draws "
        f"held less {reference_label}'s on the same draws, every set "
        "pooled, with Newcombe's interval for paired proportions (1998, "
        "method 10: Wilson score intervals combined with the pairs' "
        "correlation; it keeps its width when every pair agrees) and the "
        "discordant pairs (held by this row only / by the reference "
        "only); its p: the exact McNemar test. Δ circle position RMSE, "
        "every draw: the median over the circle's pairs of this row's "
        "RMSE less the reference's, a fall ranked worse than any RMSE "
        "(+∞ when only this row fell) and two falls a tie; its p: the "
        "exact sign test, its interval the sign test's (order statistics). "
        "The survivors' difference (the draws both held) is shown, never "
        f"read. The intervals are simultaneous over the m = {m} compared "
        f"rows: each at the Bonferroni level 1 − {alpha:g}/m = "
        f"{100 * level:.4g} %; the p-values are Holm-adjusted over the "
        "same rows, each column on its own. A reading needs the adjusted "
        f"p at most {alpha:g}, at least {paired.MIN_PAIRS} pairs and a "
        "difference at least the practical threshold fixed before the "
        f"runs: {paired.HELD_THRESHOLD:g} of the draws held, "
        f"{1000 * paired.RMSE_THRESHOLD_M:g} mm of position RMSE. A draw "
        "on which a row's part cannot act is the row without it (the same "
        f"run). Reproduce: ballbot ladder --stage {stage}.")


def compare_table(output, data, stage, reference_label, key, title):
    """The stage's comparison Table; None when ladder.json has not that
    stage or no reference."""
    known = entries(data)
    labels = [k for k in data.get(stage, {}) if k != reference_label]
    if stage not in data or reference_label not in known:
        return None
    reference = load_row(output, reference_label, known)
    rows = {k: load_row(output, k, known) for k in labels}
    body, level, m = compare_rows(reference_label, reference, rows)
    return Table(key, title, COMPARE_HEADER, body,
                 compare_note(reference_label, level, m, stage))


def _holds(result):
    """Whether a step holds, as the greedy path decided it (ladder.holds:
    the draws that ran, an error being no run)."""
    return holds({n: result.get(n, []) for n in ("hold", "circle")})


def greedy_table(data):
    rows = []
    for k, step in enumerate(data.get("greedy", [])):
        result = {n: e["draws"] for n, e in step["result"].items()}
        best = sorted(step["candidates"].items(), key=lambda kv: kv[1],
                      reverse=True)[:3]
        rows.append([str(k), step["row"],
                     *(held_text(result.get(n, [])) for n in SETS),
                     "yes" if _holds(result) else "no",
                     "; ".join(f"{p}: {s[0]} held, {s[1]:.0f} s on the ball"
                               for p, s in best)])
    return Table(
        "ladder_greedy", "The greedy path from the paper's method: at each "
        "step the part that helps most", ["step", "row", "hold held",
                                          "circle held", "light held",
                                          "holds", "best candidates"], rows,
        "Candidates are judged on the first 10 draws of each set (draws "
        "held, then seconds on the ball, then drift); the chosen step runs "
        "on all of them. A row holds when at least 90 % of its hold and of "
        "its circle draws stay on the ball to the end. Reproduce: ballbot "
        "ladder --stage greedy.")


def weight_table(data):
    rows = []
    for label, entry in data.get("weight", {}).items():
        kind, _, weight = label.partition(" horizontal weight = ")
        sets = {n: e["draws"] for n, e in entry.items()}
        seconds = []
        for name in ("hold", "circle"):
            # Error draws are not runs (as the held column leaves them
            # out).
            times = [float(r.get("fall_time_s") or r.get("sim_time_s")
                           or 0.0) for r in sets.get(name, [])
                     if r.get("status", "ok") == "ok"]
            seconds.append(f"{sum(times) / len(times):.1f}" if times
                           else "—")
        rows.append([kind, weight, held_text(sets.get("hold", [])),
                     held_text(sets.get("circle", [])), " / ".join(seconds)])
    return Table(
        "ladder_weight", "The R-MPC's extra weight on the horizontal forces "
        "(controller.mpc.horizontal_force_weight; 0: the part off)",
        ["controller", "weight (per N²)", "hold 10 s held",
         "circle 20 s held", "mean seconds on the ball (hold / circle)"],
        rows, "The first 10 draws of the hold and the circle. MIT's alpha "
        "on every force is 4e-5. Reproduce: ballbot ladder --stage weight.")


def ladder_tables(output=DEFAULT_FOLDER):
    """The Tables of the stages OUTPUT/ladder.json has ([] without it),
    in the report page's order: the paper's method plus each part, the
    greedy path, the proposed controller less each part, the weight."""
    store = Path(output) / "ladder.json"
    if not store.exists():
        return []
    data = json.loads(store.read_text())
    out = [compare_table(output, data, "paper_plus", "paper",
                         "ladder_paper", "The ladder: the paper's method "
                         "plus each of our parts alone")]
    if "greedy" in data:
        out.append(greedy_table(data))
    out.append(compare_table(output, data, "ours_minus", "proposed",
                             "ladder_ours", "The proposed controller less "
                             "each of its parts alone"))
    if "weight" in data:
        out.append(weight_table(data))
    return [t for t in out if t is not None]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    output = Path(argv[0] if argv else DEFAULT_FOLDER)
    from drake_ballbot.experiments.report_page import markdown_table
    print("\n".join(markdown_table(t) for t in ladder_tables(output)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
