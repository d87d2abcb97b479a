"""The ladder's tables (experiments/ladder.py), in markdown, with the paired
statistics of experiments/paired.py:

    python -m drake_ballbot.experiments.ladder_tables [DIR]

(DIR: docs/studies/ladder.)  Each row is compared with its reference
(the paper's method for "paper + part", the proposed controller for
"proposed - part") on the same draws, pooled over the three sets of
draws (hold, circle, light balls):

- held: the share of draws on the ball to the end, row less reference,
  Newcombe's paired interval at the table's simultaneous (Bonferroni)
  level and the exact McNemar p, Holm-adjusted over the table's rows;
- circle RMSE: the circle draws' position RMSE, row less reference, a
  fall ranked worse than any RMSE: the median, the sign test's interval
  (same level) and p (Holm); beside it the median over the draws both
  held, with their number (shown, never read);
- reading: "helps" / "hurts" when the held difference is read (adjusted
  p <= 0.05, at least 5 pairs, at least 0.15 in size), else "tracks
  better" / "tracks worse" when the RMSE difference is (at least 5 mm),
  else "not shown".

A draw on which a row's part cannot act (the ball task on a ball the
WBIC's mode leaves in reaction) is refused by the controller; it is
taken from the row without that part, which is the same run.
"""

import csv
import json
import math
from pathlib import Path
import re
import sys

from drake_ballbot.experiments import paired as stats
from drake_ballbot.experiments.sweep_results import succeeded

SETS = ("hold", "circle", "light")
_REFUSED = re.compile(r"controller\.add: (\w+): adding it changes nothing")


def _number(text):
    if text in (None, ""):
        return None
    try:
        return float(text)
    except ValueError:
        return text


def read_rows(folder):
    """results.csv of a (row, set) sweep as dicts: numbers as floats,
    booleans as bools, `draw` the case's index."""
    out = []
    with open(Path(folder) / "results.csv", newline="") as f:
        for row in csv.DictReader(f):
            parsed = {}
            for key, value in row.items():
                if value in ("True", "False"):
                    parsed[key] = value == "True"
                elif key in ("case", "status", "error", "fall_reason",
                             "scenario"):
                    parsed[key] = value
                else:
                    parsed[key] = _number(value)
            parsed["draw"] = int(row["case"].split("-")[0])
            out.append(parsed)
    return out


def entries(data):
    """{row label: {set: {"folder", "draws"}}} over every stage of
    ladder.json (a label means the same controller in every stage)."""
    out = {}
    for stage in ("paper_plus", "ours_minus", "weight"):
        out.update(data.get(stage, {}))
    for step in data.get("greedy", []):
        out.setdefault(step["row"], step["result"])
    return out


def load_row(output, label, known):
    """{set: [rows]} of a row's sweeps (the sets it ran, from their
    results.csv), refused draws replaced by the run of the row without
    the refused part (`known`: entries())."""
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
            pairs += stats.paired(reference[name], row[name], ["draw"])
    return pairs


def held_text(rows):
    outcomes = [succeeded(r) for r in rows]
    ran = [o for o in outcomes if o is not None]
    return f"{sum(ran)}/{len(ran)}" if ran else "—"


def _interval(low, high, digits):
    def one(x):
        if x is None:
            return "?"
        if math.isinf(x):
            return "+inf" if x > 0 else "−inf"
        return f"{x:+.{digits}f}"
    return f"{one(low)} to {one(high)}"


def _estimate(x, digits):
    if x is None:
        return "—"
    if math.isinf(x):
        return "a fall" if x > 0 else "the other's fall"
    return f"{x:+.{digits}f}"


def compare_table(reference_label, rows_by_label, reference):
    """Markdown rows comparing each row with the reference, Holm over
    them, intervals at the simultaneous level."""
    labels = list(rows_by_label)
    level = stats.simultaneous_level(len(labels))
    held, ranked, survivors = [], [], []
    for label in labels:
        pairs = pooled_pairs(reference, rows_by_label[label])
        held.append(stats.on_ball_difference(pairs, level))
        circle = stats.paired(reference.get("circle", []),
                              rows_by_label[label].get("circle", []),
                              ["draw"])
        ranked.append(stats.ranked_rmse_difference(circle, level=level))
        survivors.append(stats.rmse_difference(circle, level=level))
    held_p = stats.holm([h.p for h in held])
    rmse_p = stats.holm([r.p for r in ranked])
    lines = [
        f"| row | hold | circle | light | Δ held vs {reference_label} "
        f"({100 * level:.1f} % interval) | Holm p | Δ circle RMSE, falls "
        "worst, median (m) | interval | Holm p | survivors' median (n) | "
        "reading |",
        "|---|---|---|---|---|---|---|---|---|---|---|"]
    reference_counts = " | ".join(held_text(reference.get(n, []))
                                  for n in SETS)
    lines.append(f"| {reference_label} | {reference_counts} | | | | | | "
                 "| |")
    for label, h, hp, r, rp, s in zip(labels, held, held_p, ranked, rmse_p,
                                      survivors):
        counts = " | ".join(held_text(rows_by_label[label].get(n, []))
                            for n in SETS)
        reading = "not shown"
        if stats.shown(h.estimate, hp, h.n, stats.HELD_THRESHOLD):
            reading = "helps" if h.estimate > 0 else "hurts"
        elif stats.shown(r.estimate, rp, r.n, stats.RMSE_THRESHOLD_M):
            reading = ("tracks worse" if r.estimate > 0
                       else "tracks better")
        surv = (f"{s.estimate:+.4f} ({s.n})" if s.estimate is not None
                else f"— ({s.n})")
        lines.append(
            f"| {label} | {counts} | {_estimate(h.estimate, 2)} "
            f"({_interval(h.low, h.high, 2)}) | {_p(hp)} | "
            f"{_estimate(r.estimate, 4)} | {_interval(r.low, r.high, 4)} | "
            f"{_p(rp)} | {surv} | {reading} |")
    return "\n".join(lines)


def _p(p):
    return "—" if p is None else f"{p:.3g}"


def stage_table(output, data, stage, reference_label):
    known = entries(data)
    labels = [label for label in data.get(stage, {})
              if label != reference_label]
    reference = load_row(output, reference_label, known)
    rows = {label: load_row(output, label, known) for label in labels}
    return compare_table(reference_label, rows, reference)


def greedy_table(data):
    lines = ["| step | row | hold | circle | light | holds (>= 90 % of "
             "hold and circle) | best candidates (draws held, seconds on "
             "the ball) |", "|---|---|---|---|---|---|---|"]
    for k, step in enumerate(data.get("greedy", [])):
        result = {name: entry["draws"]
                  for name, entry in step["result"].items()}
        counts = " | ".join(held_text(result.get(n, [])) for n in SETS)
        holds = all(
            (lambda rows: rows and sum(bool(succeeded(r)) for r in rows)
             >= 0.9 * len(rows))(result.get(n, []))
            for n in ("hold", "circle"))
        best = sorted(step["candidates"].items(), key=lambda kv: kv[1],
                      reverse=True)[:3]
        lines.append(f"| {k} | {step['row']} | {counts} | "
                     f"{'yes' if holds else 'no'} | "
                     + ", ".join(f"{p} ({s[0]}, {s[1]:.0f} s)"
                                 for p, s in best) + " |")
    return "\n".join(lines)


def weight_table(data):
    lines = ["| controller | horizontal weight (per N²) | hold 10 s held | "
             "circle 20 s held | mean seconds on the ball (hold, circle) |",
             "|---|---|---|---|---|"]
    for label, entry in data.get("weight", {}).items():
        kind, _, weight = label.partition(" horizontal weight = ")
        sets = {name: e["draws"] for name, e in entry.items()}
        seconds = []
        for name in ("hold", "circle"):
            rows = sets.get(name, [])
            times = [float(r.get("fall_time_s") or r.get("sim_time_s")
                           or 0.0) for r in rows]
            seconds.append(f"{sum(times) / len(times):.1f}" if times
                           else "—")
        lines.append(f"| {kind} | {weight} | "
                     f"{held_text(sets.get('hold', []))} | "
                     f"{held_text(sets.get('circle', []))} | "
                     f"{', '.join(seconds)} |")
    return "\n".join(lines)


def tables(output):
    """{name: markdown} of the stages ladder.json has."""
    data = json.loads((Path(output) / "ladder.json").read_text())
    out = {}
    if "paper_plus" in data:
        out["paper_plus"] = stage_table(output, data, "paper_plus", "paper")
    if "ours_minus" in data:
        out["ours_minus"] = stage_table(output, data, "ours_minus",
                                        "proposed")
    if "greedy" in data:
        out["greedy"] = greedy_table(data)
    if "weight" in data:
        out["weight"] = weight_table(data)
    return out


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    output = Path(argv[0] if argv else "docs/studies/ladder")
    for name, table in tables(output).items():
        print(f"\n### {name}\n\n{table}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
