"""The report's experiment set, as data: each `Experiment` a sweep (its
scenario, overrides, grid, duration and the duration of --quick), and the
paper's numbers to set beside this project's.

The sections of the page read their runs by experiment name, so an
experiment's numbers can change without touching the code that presents
them.
"""

import dataclasses as dc

from drake_ballbot.experiments.sweep_cases import grid_cases, sample_cases
from drake_ballbot.scenario.controller import (
    DEFAULT_PARTS,
    PAPER_PARTS,
    PART_NAMES,
)

CONTROLLERS = ("proposed", "paper", "baseline")
MAP_MASSES = (0.3, 0.5, 1.0, 2.0, 4.0)          # kg
MAP_RADII = (0.4, 0.5, 0.6, 0.8, 1.0)           # m
QUICK_MASSES = (0.5, 2.0)
QUICK_RADII = (0.5, 1.0)
FORCE_WINDOW = 10.0   # s, the paper's contact-force MSE window
# The inflated 1 kg ball's map (issue 20): radius x gauge pressure, from
# under DrEureka's 0.35 m to its 0.45 m, 1200 Pa (too soft to stand on) to
# 2400 Pa.
YOGA_RADII = (0.28, 0.3, 0.325, 0.375, 0.45)       # m
YOGA_PRESSURES = (1200.0, 1600.0, 2400.0)           # Pa
QUICK_YOGA_RADII = (0.325, 0.45)
QUICK_YOGA_PRESSURES = (1600.0, 2400.0)

# The paired Monte Carlo (issue 19): every variant on the same draws of the
# circle, and the light-ball hold.
MC_RANGES = {"ball.mass": (1.0, 4.0), "ball.radius": (0.7, 1.2),
             "ball.friction": (0.6, 1.0),
             "initial.robot_offset.0": (-0.05, 0.05),
             "initial.robot_offset.1": (-0.05, 0.05)}
MC_RUNS, MC_SEED, MC_DURATION = 20, 1, 20.0
LIGHT_MASSES, LIGHT_RADIUS, LIGHT_DURATION = (0.3, 0.5), 0.5, 15.0
# Our additions to the paper's method (the ladder's rungs).
ADDITIONS = tuple(p for p in PART_NAMES if p not in PAPER_PARTS)
# The fewest additions found with which the paper's method holds the
# paper's ball 10 s (docs/results.md, "The paper's controller").
PAPER_HOLDS_WITH = ("force_split", "relative_damping")

# The paper's results (design.md section 6), to set beside this project's.
PAPER = {
    "ramp": ("0.75 m/s", "well below, steady error"),
    "force_mse": ("1810.2 N²", "2109.4 N²"),
    "force_ratio": ("0.86", ""),
    "map": ("0.5 kg / 0.5 m", "4 kg / 0.8 m"),
    "paths": ("line, sinusoid, circle r = 0.7 m, in-place turn", "-"),
    "gaits": ("trot, bound, pronk", "-"),
    "pitch": ("about 0.2 rad steady offset", "-"),
}


@dc.dataclass(frozen=True)
class Experiment:
    """One sweep of the report.

    Args:
        name: its folder under DIR/runs/, and how the sections find it.
        scenario: a scenario in diagrams/ (name or file).
        duration, quick_duration: simulated seconds in the full report and
            with --quick.
        overrides: `KEY=VALUE` strings for every case.
        grid: {key: values} swept (every combination); None: one case.
        quick_grid: the grid with --quick (None: the same grid).
        keep_logs: keep log.npz (the figures need the time series).
        browsable: also keep replay.html and the run's own plots.
        ladder: a grid key climbed from its smallest value, stopping at the
            first case that stays up (sweep's --ladder): for "the lightest
            ball held" without running the heavier ones.
        in_quick: also run with --quick (False: the full report only; the
            page shows "—" where its numbers would be).
    """
    name: str
    scenario: str
    duration: float
    quick_duration: float
    overrides: tuple = ()
    grid: dict | None = None
    quick_grid: dict | None = None
    keep_logs: bool = False
    browsable: bool = False
    ladder: str | None = None
    in_quick: bool = True
    sample: tuple | None = None     # (ranges, runs, seed): --sample cases
    sample_count: int | None = None  # only the first draws of `sample`

    def cases(self, quick):
        if self.sample is not None:
            return sample_cases(*self.sample)[:self.sample_count]
        grid = self.quick_grid if quick and self.quick_grid else self.grid
        return grid_cases(grid or {})

    def base(self):
        shown = "true" if self.browsable else "false"
        return [*self.overrides, f"output.replay={shown}",
                f"output.plots={shown}"]


# The two methods (ours and the paper's as published) on the paths and
# gaits that only the proposed controller ran before.
METHODS = ("proposed", "paper")


def _controllers(name, scenario, duration, quick_duration, **kwargs):
    return Experiment(name, scenario, duration, quick_duration,
                      grid={"controller.kind": CONTROLLERS}, **kwargs)


EXPERIMENTS = (
    # Fig. 3: step to 0.3 m/s, then 0.05 m/s^2 up to 1.5 m/s.
    _controllers("ramp", "ball_ramp", 30.0, 8.0, keep_logs=True),
    # Fig. 4, 5, 7 and the contact-force MSE.
    _controllers("circle", "ball_circle", 40.0, 10.0, keep_logs=True,
                 browsable=True),
    # The baseline with the moving support (docs/results.md).
    Experiment("circle_baseline_moving_support", "ball_circle", 40.0, 10.0,
               overrides=("controller.kind=baseline",
                          "controller.moving_support=true"), keep_logs=True),
    # The paper's steady pitch: the lean made by the trunk's attitude
    # (reference.lean: trunk) instead of the centre of mass's offset.
    Experiment("circle_trunk_lean", "ball_circle", 40.0, 10.0,
               overrides=("reference.lean=trunk",)),
    # Fig. 6 (with the circle); the paper's method on each too.
    Experiment("line", "ball_line", 20.0, 6.0, keep_logs=True,
               grid={"controller.kind": METHODS}),
    Experiment("sinusoid", "ball_sinusoid", 30.0, 6.0, keep_logs=True,
               grid={"controller.kind": METHODS}),
    Experiment("turn", "ball_turn", 20.0, 6.0, keep_logs=True,
               grid={"controller.kind": METHODS}),
    # Gaits on the ball (trot: the circle).
    Experiment("bound", "ball_bound", 20.0, 4.0,
               grid={"controller.kind": METHODS}),
    Experiment("pronk", "ball_pronk", 20.0, 4.0,
               grid={"controller.kind": METHODS}),
    # The stabilization map: the lightest and smallest ball held 15 s.
    Experiment("map", "ball_hold", 15.0, 4.0, grid={
        "controller.kind": CONTROLLERS, "ball.mass": MAP_MASSES,
        "ball.radius": MAP_RADII}, quick_grid={
        "controller.kind": CONTROLLERS, "ball.mass": QUICK_MASSES,
        "ball.radius": QUICK_RADII}),
    # The inflated 1 kg ball's map: the smallest held at each pressure.
    Experiment("yoga_map", "yoga_ball_hold", 15.0, 4.0, grid={
        "controller.kind": CONTROLLERS, "ball.radius": YOGA_RADII,
        "ball.pressure": YOGA_PRESSURES}, quick_grid={
        "controller.kind": CONTROLLERS, "ball.radius": QUICK_YOGA_RADII,
        "ball.pressure": QUICK_YOGA_PRESSURES}),
)


# The experiments the page's sections read (by name).
REQUIRED = ("ramp", "circle", "line", "sinusoid", "turn", "bound", "pronk",
            "map")


@dc.dataclass(frozen=True)
class Variant:
    """One row of the paired Monte Carlo: a controller, by its overrides.

    Args:
        label: the row's name (proposed, "proposed - part", "proposed +
            part", "paper + part").
        overrides: `KEY=VALUE` strings.
        group: controllers, ablation (the proposed controller less one of
            its parts or plus one it leaves off) or ladder (the paper's
            method plus our additions).
        part: the part removed or added (None for the controllers).
    """
    label: str
    overrides: tuple
    group: str
    part: str | None = None

    @property
    def slug(self):
        """The experiments' name stem: mc_<slug>, mc_<slug>_light."""
        return self.label.replace(" + ", "_plus_").replace(
            " - ", "_minus_").replace(" ", "_")


# The order the ablation runs in (the report runs experiments in order, and
# a report cut short has the first): the parts the proposed controller has,
# each removed, the two it cannot hold without first; then the parts the
# paired Monte Carlo switched off by default (DEFAULT_PARTS), each restored.
ABLATION_ORDER = ("force_split", "relative_damping", "lean_feedforward",
                  "acceleration_feedforward", "rocking_schedule",
                  "surface_raibert", "torque_tracking", "landing_velocity",
                  "force_reference", "foot_placement",
                  "equivalent_mass", "rolling_contact", "ball_task",
                  "rolling_lever_arms", "weight_torque")


def ablation_variant(part):
    """The proposed controller less `part` (one of DEFAULT_PARTS) or plus
    it (one the defaults leave off)."""
    if part in DEFAULT_PARTS:
        return Variant(f"proposed - {part}", (
            "controller.kind=proposed", f"controller.ablate=[{part}]"),
            "ablation", part)
    return Variant(f"proposed + {part}", (
        "controller.kind=proposed", f"controller.add=[{part}]"),
        "ablation", part)


def mc_variants():
    """The Monte Carlo's rows: the three controllers, the paper's method
    plus each addition and plus the fewest additions with which it holds
    (PAPER_HOLDS_WITH), and the proposed controller less each of its parts
    and plus each part it leaves off."""
    out = [Variant(kind, (f"controller.kind={kind}",), "controllers")
           for kind in CONTROLLERS]
    out += [Variant(f"paper + {part}", (
        "controller.kind=paper", f"controller.add=[{part}]"), "ladder",
        part) for part in ADDITIONS]
    both = ",".join(PAPER_HOLDS_WITH)
    out.append(Variant("paper + " + " + ".join(PAPER_HOLDS_WITH), (
        "controller.kind=paper", f"controller.add=[{both}]"), "ladder",
        "+".join(PAPER_HOLDS_WITH)))
    out += [ablation_variant(part) for part in ABLATION_ORDER]
    return out


def mc_experiments(variants=None, ablation_draws=None):
    """Per variant: the circle on MC_RUNS draws of MC_RANGES (one seed, so
    that every variant meets the same balls and offsets) and the light
    balls held (LIGHT_MASSES at LIGHT_RADIUS).  Full report only.

    ablation_draws: the ablation rows on only the first this many draws
    (machine time: a row of 20 circles of 20 s is about 7 minutes on a
    2-core machine; the paired statistics use the draws both rows ran)."""
    out = []
    for v in variants or mc_variants():
        count = ablation_draws if v.group == "ablation" else None
        out += [
            Experiment(f"mc_{v.slug}", "ball_circle", MC_DURATION,
                       MC_DURATION, overrides=v.overrides,
                       sample=(MC_RANGES, MC_RUNS, MC_SEED),
                       sample_count=count, in_quick=False),
            Experiment(f"mc_{v.slug}_light", "ball_hold", LIGHT_DURATION,
                       LIGHT_DURATION, overrides=v.overrides,
                       grid={"ball.mass": LIGHT_MASSES,
                             "ball.radius": (LIGHT_RADIUS,)},
                       in_quick=False),
        ]
    return out


def schema_has_parts():
    """Whether this version's scenario schema has `controller.add` (the
    split parts that the Monte Carlo's rows switch)."""
    from drake_ballbot.scenario.controller import ControllerConfig
    return "add" in {f.name for f in dc.fields(ControllerConfig)}
