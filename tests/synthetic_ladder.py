"""A synthetic ladder folder (what `ballbot ladder` writes,
experiments/ladder.py) whose every outcome is chosen by the test, without
running anything:

    data = write_ladder(folder)        # folder/ladder.json, rows/.../

Each (row, set) gets a sweep folder OUTPUT/rows/<slug>/<set> with a
results.csv written as a sweep writes it (sweep_results.case_row and
write_results_csv: case "<index>-<hash>", the set's sampled keys, every
summary key, status, error), and ladder.json holds what run_ladder
stores (ladder.summarize: per row, per set, the folder and the draws),
its stages in run_ladder's order (ours_minus, paper_plus, greedy,
weight), not the tables'.

An outcome per draw: a number is a draw held to the end with that
position RMSE (m); fell(t) a fall at t s (with an RMSE of its own until
the fall, which no held figure may count); ERROR a case that ended in an
error; REFUSED the controller refusing the row's added ball_task on that
ball (a refused draw is the row without the part: ladder_tables.load_row
takes it from there).  The hashes of the case ids are each row's own (a
sweep hashes its overrides), so that only the index in the id (`draw`)
pairs the draws; ROWS' FILE_ORDER writes one row's circle shuffled, so
that pairing by row order does not either.
"""

import dataclasses as dc
import hashlib
import json
from pathlib import Path

from drake_ballbot.experiments import ladder
from drake_ballbot.experiments.sweep_results import (
    case_row,
    write_results_csv,
)
from drake_ballbot.run.metrics import SUMMARY_KEYS

ERROR = "error"
REFUSED = "refused"
ERROR_TEXT = "RuntimeError: the worker died (synthetic)"
SCENARIOS = {"hold": "ball_hold", "circle": "ball_circle",
             "light": "ball_hold"}
DURATIONS = {"hold": 10.0, "circle": 20.0, "light": 15.0}


@dc.dataclass(frozen=True)
class Fell:
    at: float


def fell(at):
    return Fell(at)


def refused_text(name):
    """The one line a sweep stores for a draw whose ball_task the
    controller refuses (control/controller.py via the scenario)."""
    return (f"ScenarioError: {SCENARIOS[name]}: controller.add: ball_task: "
            "adding it changes nothing here: this ball's WBIC mode is "
            "reaction")


def held(outcome):
    """Held to the end (a number); None for an error or a refusal."""
    if outcome in (ERROR, REFUSED):
        return None
    return not isinstance(outcome, Fell)


# --------------------------------------------------------------------------
# The paper_plus stage: the paper's method and four rows against it, on
# twelve circle and hold draws (the same balls) and six light balls.
#   A  paper + rolling_contact: holds every circle and hold draw, its
#      circle rows written shuffled; better on 7 of the 8 circle draws
#      both held.
#   B  paper + rolling_contact + ball_task: refused on circle draws 3 and
#      4 and hold draw 5 (taken from A); worse on most circle draws.
#   C  paper + relative_damping: ran only the first five circle and hold
#      draws, and no light ball.
#   D  paper + surface_raibert: falls where the paper's method holds; an
#      error on circle draw 7 and on hold draw 2.
PAPER = "paper"
A = "paper + rolling_contact"
B = "paper + rolling_contact + ball_task"
C = "paper + relative_damping"
D = "paper + surface_raibert"
# The ours_minus stage: the proposed controller and three rows.
#   E  proposed - force_split: 1 to 4 mm worse on every circle draw.
#   F  proposed - relative_damping: only the first four circle draws.
#   G  proposed - equivalent_mass - force_split - ball_bias: every draw
#      an error (no pair at all).
PROPOSED = "proposed"
E = "proposed - force_split"
F = "proposed - relative_damping"
G = "proposed - equivalent_mass - force_split - ball_bias"

OUTCOMES = {
    PAPER: {
        "circle": [0.081, fell(1.42), 0.064, 0.097, fell(0.87), 0.0724,
                   0.088, fell(2.16), 0.059, 0.093, 0.069, fell(1.05)],
        "hold": [0.0213, 0.0188, 0.0241, 0.0176, fell(3.4), 0.0229, 0.0195,
                 fell(6.1), 0.0202, 0.0167, fell(2.7), 0.0234],
        "light": [fell(0.61), fell(0.93), 0.0311, fell(1.27), fell(0.45),
                  fell(0.78)]},
    A: {
        "circle": [0.0597, 0.052, 0.0553, 0.1012, 0.047, 0.0568, 0.0569,
                   0.061, 0.0532, 0.0666, 0.0561, 0.055],
        "hold": [0.0191, 0.0203, 0.0185, 0.0172, 0.0226, 0.0199, 0.0181,
                 0.0214, 0.0207, 0.0169, 0.0232, 0.0188],
        "light": [0.0301, 0.0287, 0.0276, 0.0319, 0.0294, fell(1.12)]},
    B: {
        "circle": [0.0881, fell(1.88), 0.0763, REFUSED, REFUSED, 0.0818,
                   0.1068, fell(2.41), 0.0673, 0.0987, 0.0926, fell(0.97)],
        "hold": [fell(4.2), 0.0221, 0.0193, 0.0208, 0.0179, REFUSED, 0.0216,
                 0.0187, 0.0224, 0.0198, 0.0205, 0.0171],
        "light": [0.0322, fell(0.66), 0.0297, fell(1.31), fell(0.52),
                  0.0285]},
    C: {
        "circle": [0.0844, 0.049, fell(1.73), 0.0923, fell(0.94)],
        "hold": [0.0207, 0.0196, 0.0183, 0.0219, 0.0174]},
    D: {
        "circle": [fell(0.73), fell(1.12), 0.0952, fell(1.55), fell(0.64),
                   fell(2.08), fell(1.91), ERROR, 0.0777, fell(0.82),
                   fell(1.37), fell(0.58)],
        "hold": [fell(2.2), fell(3.9), ERROR, fell(1.6), 0.0241, 0.0215,
                 fell(5.3), 0.0228, fell(4.4), fell(2.9), 0.0236, fell(3.1)],
        "light": [fell(0.35), fell(0.41), fell(0.29), fell(0.52), fell(0.38),
                  fell(0.47)]},
    PROPOSED: {
        "circle": [0.052, 0.061, 0.047, 0.083, 0.058, 0.071, 0.066, 0.049,
                   0.090, 0.055, 0.077, 0.063],
        "hold": [0.0121, 0.0134, 0.0117, 0.0142, 0.0109, 0.0128, 0.0137,
                 0.0113, 0.0146, 0.0125, 0.0131, 0.0119],
        "light": [0.0204, fell(2.35), 0.0197, 0.0212, fell(1.84), 0.0189]},
    E: {
        "circle": [0.0541, 0.0623, 0.0504, 0.0858, 0.0597, 0.0749, 0.0671,
                   0.0516, 0.0932, 0.0565, 0.0807, 0.0653],
        "hold": [0.0131, 0.0127, fell(4.7), 0.0148, 0.0115, 0.0136,
                 fell(7.2), 0.0122, 0.0151, fell(5.9), 0.0139, 0.0124],
        "light": [0.0215, fell(1.96), fell(2.62), 0.0208, fell(1.43),
                  fell(3.05)]},
    F: {"circle": [0.0587, 0.0568, 0.0588, fell(3.35)]},
    G: {"circle": [ERROR] * 12, "hold": [ERROR] * 12, "light": [ERROR] * 6},
}
# The row each refused draw is taken from (ladder_tables.load_row).
WITHOUT_THE_PART = {B: A}
# The order of a (row, set)'s results.csv when not the draws' own.
FILE_ORDER = {(A, "circle"): (7, 2, 10, 0, 5, 11, 3, 8, 1, 9, 6, 4)}
PAPER_PLUS = (PAPER, A, B, C, D)
OURS_MINUS = (PROPOSED, E, F, G)

# --------------------------------------------------------------------------
# The greedy path: the paper's method (the same runs as its paper_plus
# row), then + force_split (circle 10 of 12: does not hold), then
# + relative_damping (hold 11 of 12, circle 10 of the 11 that ran: holds,
# as ladder.holds counts the draws that ran); each step's candidates
# (held, seconds on the ball, -drift), listed in no order.
GREEDY_1 = "paper + force_split"
GREEDY_2 = "paper + force_split + relative_damping"
GREEDY_OUTCOMES = {
    GREEDY_1: {
        "circle": [0.071, 0.066, fell(4.4), 0.083, 0.062, 0.077, 0.069,
                   fell(9.6), 0.058, 0.074, 0.08, 0.065],
        "hold": [0.018, 0.021, 0.017, 0.023, 0.019, 0.02, 0.022, 0.016,
                 0.024, 0.018, 0.021, 0.019],
        "light": [fell(0.9), fell(1.3), 0.031, fell(0.7), fell(1.1),
                  fell(0.8)]},
    GREEDY_2: {
        "circle": [0.061, 0.057, 0.064, ERROR, 0.059, 0.066, fell(12.5),
                   0.062, 0.055, 0.068, 0.06, 0.063],
        "hold": [0.015, 0.017, 0.014, 0.016, fell(8.8), 0.018, 0.013,
                 0.016, 0.015, 0.017, 0.014, 0.016],
        "light": [0.027, 0.025, 0.029, fell(2.2), 0.026, 0.028]},
}
CANDIDATES = {
    GREEDY_1: {"surface_raibert": [9, 901.7, -7.2],
               "ball_task": [3, 120.0, -12.0],
               "relative_damping": [14, 655.2, -8.0],
               "force_split": [14, 812.4, -9.1]},
    GREEDY_2: {"rolling_contact": [21, 700.0, -4.0],
               "surface_raibert": [25, 1020.4, -3.3],
               "ball_task": [18, 990.0, -5.0],
               "relative_damping": [25, 1020.4, -2.1]},
}
GREEDY = (PAPER, GREEDY_1, GREEDY_2)

# --------------------------------------------------------------------------
# The weight stage: three rows on the first five hold and circle draws.
WEIGHTS = (("paper", 0.0), ("paper", 3e-4), ("proposed", 4e-5))
WEIGHT_OUTCOMES = {
    ladder.weight_row("paper", 0.0).label: {
        "hold": [fell(1.3), fell(0.9), fell(2.6), fell(1.1), fell(0.7)],
        "circle": [fell(1.2), fell(0.8), fell(1.9), fell(1.4), fell(0.6)]},
    ladder.weight_row("paper", 3e-4).label: {
        "hold": [0.02, fell(6.4), 0.022, 0.019, fell(3.3)],
        "circle": [fell(5.2), fell(7.9), 0.071, fell(2.8), fell(11.3)]},
    ladder.weight_row("proposed", 4e-5).label: {
        "hold": [0.012, 0.013, 0.011, 0.014, 0.012],
        "circle": [0.053, 0.06, 0.049, fell(17.6), 0.058]},
}


# --------------------------------------------------------------------------
# Writing the folder.


@dc.dataclass
class Swept:
    """What ladder.summarize reads of a SweepResult."""
    rows: list
    output: Path


def slug(label):
    """A row's folder name (ladder.Row.slug)."""
    return (label.replace(" + ", "_plus_").replace(" - ", "_minus_")
            .replace(" = ", "_").replace(" ", "_"))


def set_cases(name):
    """[(keys, values)] of a set's draws: the ladder's own balls (the
    light set three of each mass)."""
    sets = ladder.draw_sets()
    if name == "light":
        light = sets["light"].cases
        half = len(light) // 2
        return [light[i] for i in (0, 1, 2, half, half + 1, half + 2)]
    return list(sets[name].cases)


def case_id(label, name, index):
    digest = hashlib.sha256(f"{label}/{name}/{index}".encode()).hexdigest()
    return f"{index:03d}-{digest[:8]}"


def summary(name, outcome):
    """A case's summary.json figures for an outcome (metrics' keys)."""
    out = dict.fromkeys(SUMMARY_KEYS)
    out.update(scenario=SCENARIOS[name], wall_time_s=41.5,
               real_time_factor=0.4)
    if isinstance(outcome, Fell):
        out.update(sim_time_s=outcome.at, fell=True, on_ball=False,
                   fall_time_s=outcome.at, fall_reason="trunk tilt",
                   # Its RMSE until the fall: no held figure may count it.
                   ball_position_rmse_m=0.9 + outcome.at / 100)
    else:
        out.update(sim_time_s=DURATIONS[name], fell=False, on_ball=True,
                   ball_position_rmse_m=outcome)
    return out


def sweep_rows(label, name, outcomes):
    """The rows of a (row, set) sweep (case_row), in the draws' order."""
    cases = set_cases(name)
    rows = []
    for index, outcome in enumerate(outcomes):
        case = case_id(label, name, index)
        if outcome == ERROR:
            rows.append(case_row(case, cases[index], {}, error=ERROR_TEXT))
        elif outcome == REFUSED:
            rows.append(case_row(case, cases[index], {},
                                 error=refused_text(name)))
        else:
            rows.append(case_row(case, cases[index],
                                 summary(name, outcome)))
    return rows


def write_row(output, label, outcomes):
    """{set: Swept} of a row, each results.csv written in FILE_ORDER."""
    out = {}
    for name, draws in outcomes.items():
        folder = Path(output) / "rows" / slug(label) / name
        folder.mkdir(parents=True, exist_ok=True)
        rows = sweep_rows(label, name, draws)
        order = FILE_ORDER.get((label, name), range(len(rows)))
        rows = [rows[i] for i in order]
        write_results_csv(folder / "results.csv", list(set_cases(name)[0]),
                          rows)
        out[name] = Swept(rows, folder)
    return out


def write_ladder(output, stages=("ours_minus", "paper_plus", "greedy",
                                 "weight")):
    """Writes OUTPUT/ladder.json and the rows' sweep folders of `stages`;
    returns ladder.json's data."""
    output = Path(output)
    data = {}
    written = {}

    def row(label, outcomes):
        if label not in written:
            written[label] = write_row(output, label, outcomes)
        return written[label]

    for stage in stages:
        if stage == "paper_plus":
            data[stage] = ladder.summarize(
                {k: row(k, OUTCOMES[k]) for k in PAPER_PLUS}, output)
        elif stage == "ours_minus":
            data[stage] = ladder.summarize(
                {k: row(k, OUTCOMES[k]) for k in OURS_MINUS}, output)
        elif stage == "greedy":
            data[stage] = [
                {"row": k, "result": ladder.summarize(
                    {k: row(k, {**OUTCOMES, **GREEDY_OUTCOMES}[k])},
                    output)[k], "candidates": CANDIDATES.get(k, {})}
                for k in GREEDY]
        elif stage == "weight":
            data[stage] = ladder.summarize(
                {k: row(k, v) for k, v in WEIGHT_OUTCOMES.items()}, output)
    output.mkdir(parents=True, exist_ok=True)
    (output / "ladder.json").write_text(json.dumps(data, indent=1))
    return data
