"""The ladder: which of our parts the paper's method needs, and which of
ours carry the proposed controller, each row a paired Monte Carlo on the
same random draws (docs/results.md, "The ladder").

    ballbot ladder [--output DIR] [--stage paper_plus|ours_minus|greedy|weight
                   ...] [--workers N]

(DIR: docs/studies/ladder, where the repository keeps its results.)

Every row runs on three sets of draws, the same for every row:

    circle  ball_circle 20 s on CIRCLE_DRAWS balls of MC_RANGES (mass
            1-4 kg, radius 0.7-1.2 m, friction 0.6-1, start +-5 cm);
    hold    ball_hold 10 s on the same balls;
    light   ball_hold 15 s on LIGHT_DRAWS balls per mass of LIGHT_MASSES
            (radius 0.5 m +-10 %, friction 0.6-1, start +-5 cm).

A row *holds* when at least HOLDS_FRACTION of its hold and of its circle
draws stay on the ball for the whole run.  The stages:

    paper_plus   the paper's method plus each of our parts alone;
    ours_minus   the proposed controller less each of its parts alone (a
                 part others need goes with them: the row says so);
    greedy       from the paper's method, at each step the part that
                 helps most (candidates judged on the first
                 CANDIDATE_DRAWS draws, the chosen step on all), until a
                 row holds;
    weight       the horizontal-force weight swept (HORIZONTAL_WEIGHTS,
                 0 being the part off) for the three controllers, on the
                 first CANDIDATE_DRAWS draws of the hold and the circle.

Each (row, set) is a sweep in OUTPUT/rows/<row>/<set> (summary.json per
case, results.csv, sweep.json with the commit): a ladder cut short
resumes with the same command, finished cases skipped.  The rows'
figures are in OUTPUT/ladder.json (rows, per set: the outcomes of every
draw); the tables and their statistics are ladder_tables.py's, which
the report shows.
"""

import dataclasses as dc
import json
from pathlib import Path
import sys

from drake_ballbot.experiments.sweep_cases import (
    prepare_sweep,
    sample_cases,
)
from drake_ballbot.experiments.sweep_engine import run_sweeps
from drake_ballbot.experiments.sweep_results import (
    case_row,
    read_summary,
    succeeded,
    write_results_csv,
)
from drake_ballbot.scenario.controller import (
    DEFAULT_PARTS,
    PAPER_PARTS,
    PART_NAMES,
)

MC_RANGES = {"ball.mass": (1.0, 4.0), "ball.radius": (0.7, 1.2),
             "ball.friction": (0.6, 1.0),
             "initial.robot_offset.0": (-0.05, 0.05),
             "initial.robot_offset.1": (-0.05, 0.05)}
MC_SEED, CIRCLE_DRAWS = 1, 20
LIGHT_MASSES, LIGHT_RADIUS, LIGHT_DRAWS, LIGHT_SEED = (0.3, 0.5), 0.5, 10, 2
LIGHT_RANGES = {"ball.radius": (0.9 * LIGHT_RADIUS, 1.1 * LIGHT_RADIUS),
                "ball.friction": (0.6, 1.0),
                "initial.robot_offset.0": (-0.05, 0.05),
                "initial.robot_offset.1": (-0.05, 0.05)}
HOLDS_FRACTION = 0.9
CANDIDATE_DRAWS = 10
HORIZONTAL_WEIGHTS = (0.0, 4e-5, 1e-4, 3e-4, 1e-3)
QUIET = ("output.replay=false", "output.plots=false")
# Our parts: those the paper's method lacks.
OURS = tuple(p for p in PART_NAMES if p not in PAPER_PARTS)
# What a part needs switched on with it (control/controller.py NEEDS and
# FEEDS): added to the paper's method, a part comes with these.
ADD_WITH = {"ball_task": ("rolling_contact",)}
# What goes with a removed part (it would be left with nothing to do).
REMOVE_WITH = {"equivalent_mass": ("force_split", "ball_bias"),
               "torque_tracking": ("acceleration_feedforward",)}


@dc.dataclass(frozen=True)
class DrawSet:
    """One set of draws: a scenario, its duration and its cases."""
    name: str
    scenario: str
    duration: float
    cases: tuple

    def first(self, count):
        return dc.replace(self, cases=self.cases[:count])


def draw_sets():
    balls = tuple(sample_cases(MC_RANGES, CIRCLE_DRAWS, MC_SEED))
    light = tuple({"ball.mass": mass, **draw} for mass in LIGHT_MASSES
                  for draw in sample_cases(LIGHT_RANGES, LIGHT_DRAWS,
                                           LIGHT_SEED))
    return {"circle": DrawSet("circle", "ball_circle", 20.0, balls),
            "hold": DrawSet("hold", "ball_hold", 10.0, balls),
            "light": DrawSet("light", "ball_hold", 15.0, light)}


@dc.dataclass(frozen=True)
class Row:
    """A controller: its kind, the parts added to and removed from the
    kind's, and other overrides; its label names them."""
    kind: str
    add: tuple = ()
    ablate: tuple = ()
    extra: tuple = ()
    name: str = ""

    @property
    def label(self):
        if self.name:
            return self.name
        return (self.kind + "".join(f" + {p}" for p in self.add)
                + "".join(f" - {p}" for p in self.ablate))

    @property
    def slug(self):
        return (self.label.replace(" + ", "_plus_").replace(" - ", "_minus_")
                .replace(" = ", "_").replace(" ", "_"))

    @property
    def overrides(self):
        out = [f"controller.kind={self.kind}"]
        if self.add:
            out.append(parts_override("add", self.add))
        if self.ablate:
            out.append(parts_override("ablate", self.ablate))
        return (*out, *self.extra)


def parts_override(key, parts):
    return f"controller.{key}=[{','.join(parts)}]"


def paper_plus(parts):
    """The paper's method plus `parts` (each with what it needs)."""
    added = []
    for part in parts:
        for name in (*ADD_WITH.get(part, ()), part):
            if name not in added:
                added.append(name)
    return Row("paper", tuple(added))


def ours_minus(part):
    """The proposed controller less `part` (and what would be left with
    nothing to do without it)."""
    return Row("proposed", (), (part, *REMOVE_WITH.get(part, ())))


def weight_row(kind, weight):
    name = f"{kind} horizontal weight = {weight:g}"
    if weight == 0:
        return Row(kind, name=name)
    return Row(kind, ("horizontal_force_weight",),
               extra=(f"controller.mpc.horizontal_force_weight={weight}",),
               name=name)


def effective(row, draws):
    """The row as it runs on `draws`: parts it adds or removes that cannot
    act on that scenario (control/controller.py idle_parts: a hold never
    accelerates, so the lean feed-forward has nothing to do there) are
    dropped, so that the row shares the runs of the row it equals."""
    from drake_ballbot.control.controller import controller_parts, idle_parts
    from drake_ballbot.scenario.names import resolve_scenario_path
    from drake_ballbot.run.scenarios import load_scenario
    from drake_ballbot.run.simulation import ball_parameters
    from drake_ballbot.experiments.sweep_cases import override_text
    first = [override_text(k, v) for k, v in draws.cases[0].items()]
    scenario = load_scenario(resolve_scenario_path(draws.scenario),
                             [*row.overrides, *first])
    ball = ball_parameters(scenario)
    parts = controller_parts(scenario)
    idle = idle_parts(scenario, ball, {**parts, **dict.fromkeys(
        (*row.add, *row.ablate), True)})
    add = tuple(p for p in row.add if p not in idle)
    ablate = tuple(p for p in row.ablate if p not in idle)
    if (add, ablate) == (row.add, row.ablate):
        return row
    return Row(row.kind, add, ablate, row.extra)


def row_sweeps(row, sets, output):
    out = []
    for s in sets:
        run = effective(row, s)
        out.append(prepare_sweep(
            s.scenario, [*run.overrides, *QUIET], list(s.cases),
            duration=s.duration,
            output=Path(output) / "rows" / run.slug / s.name))
    return out


def run_rows(rows, sets, output, workers=None):
    """{row label: {set name: SweepResult}}, every (row, set) sweep run
    together (resumed where finished)."""
    sweeps = [sw for row in rows for sw in row_sweeps(row, sets, output)]
    results = iter(run_sweeps(sweeps, workers=workers))
    return {row.label: {s.name: next(results) for s in sets} for row in rows}


@dc.dataclass
class Finished:
    """A sweep's finished cases, read without running the rest."""
    rows: list
    output: Path


def finished_rows(rows, sets, output):
    """run_rows' shape over the cases that have finished (their
    summary.json), nothing run; each (row, set) folder's results.csv is
    written for them."""
    out = {}
    for row in rows:
        out[row.label] = {}
        for s, sweep in zip(sets, row_sweeps(row, sets, output)):
            done = []
            for case_id, values in sweep.cases:
                summary = read_summary(sweep.output / "cases" / case_id)
                if summary is not None:
                    done.append(case_row(case_id, values, summary))
            if done:
                sweep.output.mkdir(parents=True, exist_ok=True)
                write_results_csv(sweep.output / "results.csv", sweep.keys,
                                  done)
                out[row.label][s.name] = Finished(done, sweep.output)
    return out


def draws_of(result):
    """{set name: [row per draw]} of run_rows' entry for one row."""
    return {name: sweep.rows for name, sweep in result.items()}


def held_fraction(rows):
    outcomes = [succeeded(r) for r in rows]
    outcomes = [o for o in outcomes if o is not None]
    return sum(outcomes) / len(outcomes) if outcomes else 0.0


def holds(result):
    """Whether a row holds: HOLDS_FRACTION of its hold and circle draws
    stay on the ball."""
    return all(held_fraction(result[name]) >= HOLDS_FRACTION
               for name in ("hold", "circle"))


def candidate_score(result):
    """How much a step helps, larger better: the draws held over its sets,
    then the time on the ball (a fall late beats a fall early), then less
    drift."""
    held = sum(bool(succeeded(r)) for rows in result.values() for r in rows)
    seconds = sum(float(r.get("fall_time_s") or r.get("sim_time_s") or 0.0)
                  for rows in result.values() for r in rows)
    drift = sum(float(r.get("ball_position_rmse_m") or 1.0)
                for rows in result.values() for r in rows)
    return (held, round(seconds, 3), -drift)


def greedy(output, workers=None, log=print):
    """The greedy path from the paper's method: [(step row, result,
    candidates {part: score})], ending at the first row that holds or
    when no part is left."""
    sets = draw_sets()
    full = list(sets.values())
    few = [s.first(CANDIDATE_DRAWS) for s in full]
    chosen, path = [], []
    start_swept = run_rows([paper_plus([])], full, output,
                           workers)["paper"]
    start = draws_of(start_swept)
    path.append(("paper", start_swept, {}))
    if holds(start):
        return path
    while True:
        candidates = [p for p in OURS if p not in chosen
                      and p not in sum((ADD_WITH.get(c, ()) for c in chosen),
                                       ())]
        if not candidates:
            return path
        rows = [paper_plus([*chosen, p]) for p in candidates]
        judged = run_rows(rows, few, output, workers)
        scores = {p: candidate_score(draws_of(judged[r.label]))
                  for p, r in zip(candidates, rows)}
        best = max(candidates, key=lambda p: scores[p])
        chosen.append(best)
        step = paper_plus(chosen)
        swept = run_rows([step], full, output, workers)[step.label]
        result = draws_of(swept)
        log(f"greedy step {len(chosen)}: + {best} "
            f"(held {candidate_score(result)[0]} of "
            f"{sum(len(v) for v in result.values())})")
        path.append((step.label, swept, {p: list(s) for p, s in
                                         scores.items()}))
        if holds(result):
            return path


def stage_rows(stage):
    if stage == "paper_plus":
        return [paper_plus([])] + [paper_plus([p]) for p in OURS]
    if stage == "ours_minus":
        return [Row("proposed")] + [ours_minus(p) for p in DEFAULT_PARTS]
    if stage == "weight":
        return [weight_row(kind, w) for kind in ("paper", "baseline",
                                                 "proposed")
                for w in HORIZONTAL_WEIGHTS]
    raise ValueError(f"unknown stage {stage!r}")


def summarize(results, output):
    """ladder.json's shape: per row, per set, the folder of its sweep
    (relative to `output`) and each draw's outcome."""
    keep = ("case", "status", "on_ball", "fell", "fall_time_s",
            "fall_reason", "ball_position_rmse_m", "sim_time_s")
    return {label: {name: {
        "folder": str(Path(sweep.output).relative_to(output)),
        "draws": [{k: r.get(k) for k in keep} for r in sweep.rows]}
        for name, sweep in sets.items()}
        for label, sets in results.items()}


STAGES = ("ours_minus", "paper_plus", "greedy", "weight")
DEFAULT_OUTPUT = Path("docs") / "studies" / "ladder"


def run_ladder(output=DEFAULT_OUTPUT, stages=STAGES, workers=None,
               log=print, finished=False):
    """Runs `stages` into `output` (resumed) and writes ladder.json; with
    `finished`, runs nothing and writes ladder.json from the cases that
    have finished (the greedy path, which decides as it runs, is left
    as the last full run wrote it)."""
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    store = output / "ladder.json"
    data = json.loads(store.read_text()) if store.exists() else {}
    sets = draw_sets()
    if finished:
        for stage in stages:
            if stage == "greedy":
                continue
            chosen = (list(sets.values()) if stage != "weight" else
                      [sets[n].first(CANDIDATE_DRAWS)
                       for n in ("hold", "circle")])
            data[stage] = summarize(finished_rows(stage_rows(stage), chosen,
                                                  output), output)
        store.write_text(json.dumps(data, indent=1))
        log(f"finished cases of {', '.join(stages)}: written to {store}")
        return data
    for stage in stages:
        if stage == "greedy":
            path = greedy(output, workers, log)
            data["greedy"] = [{"row": label, "result": summarize(
                {label: result}, output)[label], "candidates": scores}
                for label, result, scores in path]
        elif stage == "weight":
            few = [sets[n].first(CANDIDATE_DRAWS) for n in ("hold",
                                                           "circle")]
            data["weight"] = summarize(run_rows(stage_rows(stage), few,
                                                output, workers), output)
        else:
            data[stage] = summarize(run_rows(stage_rows(stage),
                                             list(sets.values()), output,
                                             workers), output)
        store.write_text(json.dumps(data, indent=1))
        log(f"{stage}: written to {store}")
    return data


def add_command(subparsers):
    """Adds `ballbot ladder` to the `ballbot` parser."""
    ladder = subparsers.add_parser(
        "ladder", help="which parts the paper's method needs and which "
        "carry ours (hours)",
        description=__doc__.split("\n\n")[0])
    ladder.add_argument("--output", type=Path, default=DEFAULT_OUTPUT,
                        help=f"results folder (default {DEFAULT_OUTPUT})")
    ladder.add_argument("--stage", action="append", choices=STAGES,
                        help="run only this stage (repeat; default all, "
                        "in this order: " + ", ".join(STAGES) + ")")
    ladder.add_argument("--workers", type=int, default=None)
    ladder.add_argument("--finished", action="store_true",
                        help="run nothing: write ladder.json (and each "
                        "folder's results.csv) from the cases that have "
                        "finished, for the tables of a ladder cut short")
    ladder.set_defaults(handler=command)


def command(args):
    run_ladder(args.output, args.stage or STAGES, args.workers,
               finished=args.finished)
    return 0


def main(argv=None):
    import argparse
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    add_command(sub)
    args = parser.parse_args(["ladder", *(argv if argv is not None
                                          else sys.argv[1:])])
    return args.handler(args)


if __name__ == "__main__":
    sys.exit(main())
