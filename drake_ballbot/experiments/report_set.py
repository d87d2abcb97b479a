"""The report's experiment set, as data: each `Experiment` a sweep (its
scenario, overrides, grid, duration and the duration of --quick), and the
paper's numbers to set beside this project's.

The sections of the page read their runs by experiment name, so an
experiment's numbers can change without touching the code that presents
them.
"""

import dataclasses as dc

from drake_ballbot.experiments.sweep_cases import grid_cases

CONTROLLERS = ("proposed", "paper", "baseline")
MAP_MASSES = (0.3, 0.5, 1.0, 2.0, 4.0)          # kg
MAP_RADII = (0.4, 0.5, 0.6, 0.8, 1.0)           # m
QUICK_MASSES = (0.5, 2.0)
QUICK_RADII = (0.5, 1.0)
FORCE_WINDOW = 10.0   # s, the paper's contact-force MSE window
# The inflated 1 kg ball's map: radius x gauge pressure, from
# under DrEureka's 0.35 m to its 0.45 m, 1200 Pa (too soft to stand on) to
# 2400 Pa.
YOGA_RADII = (0.28, 0.3, 0.325, 0.375, 0.45)       # m
YOGA_PRESSURES = (1200.0, 1600.0, 2400.0)           # Pa
QUICK_YOGA_RADII = (0.325, 0.45)
QUICK_YOGA_PRESSURES = (1600.0, 2400.0)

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

    def cases(self, quick):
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
    # Standing on the paper's ball, each controller, before any path.
    _controllers("stand", "ball_hold", 10.0, 4.0),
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
