"""What each part of the loaded ball model buys: a soft-ball scenario run
with the controller's BallParameters as simulation.ball_parameters builds
them, then with one field at a time put back to its rigid-ball value, then
with the rigid model (controller.ball_model: rigid).  docs/design.md, "The
loaded ball".

    python examples/loaded_ball_parts.py yoga_ball_circle --duration 30
"""

import argparse
import dataclasses as dc

from drake_ballbot.run import simulation
from drake_ballbot.run.logs import quiet_drake_logs
from drake_ballbot.scenario import load_scenario, resolve_scenario_path

BUILD = simulation.ball_parameters


def rigid_value(field, loaded):
    """`field` of `loaded` (BallParameters) as the rigid model has it."""
    return {"radius": loaded.unloaded_radius,
            "surface_radius": loaded.unloaded_radius,
            "centre_height": None, "foothold_scale": 1.0}[field]


def variants(scenario):
    """(label, the BallParameters builder) for each row."""
    rows = [("loaded model", BUILD)]
    for field in ("foothold_scale", "centre_height", "radius",
                  "surface_radius"):
        def one_off(s, field=field):
            loaded = BUILD(s)
            return dc.replace(loaded, **{field: rigid_value(field, loaded)})
        rows.append((f"less {field}", one_off))
    return rows


def outcome(result):
    if result.fell:
        return f"fell {result.fall_time:.2f} s ({result.fall_reason})"
    return f"held, {result.summary['ball_position_rmse_m']:.4f} m"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="yoga_ball_hold")
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    quiet_drake_logs()
    path = resolve_scenario_path(args.scenario)
    quiet = ["output.plots=false", "output.replay=false"]
    scenario = load_scenario(path, quiet)
    for label, build in variants(scenario):
        simulation.ball_parameters = build
        result = simulation.simulate(load_scenario(path, quiet),
                                     duration=args.duration)
        print(f"{label:24} {outcome(result)}", flush=True)
    simulation.ball_parameters = BUILD
    rigid = simulation.simulate(load_scenario(
        path, quiet + ["controller.ball_model=rigid"]),
        duration=args.duration)
    print(f"{'rigid model':24} {outcome(rigid)}")


if __name__ == "__main__":
    main()
