"""How the stance feet slide over the ball: a run's feet, from the plant's
state, by time since each foot touched the ball.

A foot's slip is its centre's velocity less that of the ball's material
at the same point and less its own rolling (the foot sphere turning with
the shank about its contact point, the lever r_foot less the dimple's
share as the estimator models it), its tangential part, in the trunk's
frame.  A foot is in contact while its centre is deeper than
`--contact-depth` in the unloaded sphere (R + r_foot from the centre).
docs/limits.md, "The inflated ball".

    python examples/foot_slip.py yoga_ball_circle --duration 6
"""

import argparse

import numpy as np

from drake_ballbot.core import robot
from drake_ballbot.core.rotations import quaternion_to_rotation
from drake_ballbot.estimation.estimator import (
    feet_relative,
    shank_angular_velocity,
)
from drake_ballbot.estimation.trunk_filter import contact_lever
from drake_ballbot.run.interface import foot_sinkage
from drake_ballbot.run.logs import quiet_drake_logs
from drake_ballbot.run.simulation import simulate
from drake_ballbot.scenario import load_scenario, resolve_scenario_path


def slips(log, radius, contact_fraction):
    """(slip in the trunk frame (n x 4 x 3), depth (n x 4)) per sample."""
    rs, bs = log["robot_state"], log["ball_state"]
    out, depths = [], []
    for x, b in zip(rs, bs):
        R_WB, w_WB = quaternion_to_rotation(x[:4]), x[19:22]
        r_WF, rdot_WF = feet_relative(R_WB, x[7:19], x[25:37], w_WB)
        offset = x[4:7] + r_WF - b[4:7]
        distance = np.linalg.norm(offset, axis=1)
        n = offset / distance[:, None]
        depth = radius + robot.FOOT_RADIUS - distance
        w_ball, v_ball = b[7:10], b[10:13]
        lever = contact_lever(robot.FOOT_RADIUS, contact_fraction,
                              np.maximum(depth, 0.0))
        w_S = shank_angular_velocity(R_WB, x[7:19], x[25:37], w_WB)
        slip = (x[22:25] + rdot_WF - v_ball - np.cross(w_ball, offset)
                - np.cross(w_S - w_ball, lever[:, None] * n))
        slip -= np.sum(slip * n, axis=1)[:, None] * n
        out.append(slip @ R_WB)
        depths.append(depth)
    return np.array(out), np.array(depths)


def since_contact(in_contact, dt):
    """Time since each contact began (-1 out of contact), per sample."""
    since = np.full(in_contact.shape, -1.0)
    running = np.zeros(in_contact.shape[1])
    for k, touching in enumerate(in_contact):
        running = np.where(touching, running + dt, 0.0)
        since[k] = np.where(touching, running - dt, -1.0)
    return since


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="yoga_ball_circle")
    parser.add_argument("--duration", type=float, default=6.0)
    parser.add_argument("--set", action="append", default=[],
                        dest="overrides", metavar="KEY=VALUE")
    parser.add_argument("--contact-depth", type=float, default=0.003)
    parser.add_argument("--bin", type=float, default=0.008)
    parser.add_argument("--skip", type=float, default=1.0,
                        help="seconds left out at the start")
    args = parser.parse_args()
    quiet_drake_logs()
    scenario = load_scenario(resolve_scenario_path(args.scenario), [
        *args.overrides, "output.plots=false", "output.replay=false"])
    if scenario.ball is None:
        parser.error("the scenario has no ball")
    sinkage = foot_sinkage(scenario)
    result = simulate(scenario, duration=args.duration)
    t = result.log["time"]
    slip, depth = slips(result.log, scenario.ball.radius,
                        sinkage.contact_fraction if sinkage else 0.0)
    since = since_contact(depth > args.contact_depth, t[1] - t[0])
    outcome = (f"fell at {result.fall_time:.2f} s" if result.fell
               else "held")
    print(f"{args.scenario}: {outcome}; samples after {args.skip} s")
    print("leg  since contact  |slip| m/s  slip x, y (trunk) m/s  depth m")
    for i, leg in enumerate(robot.LEGS):
        for start in np.arange(0.0, since[:, i].max(), args.bin):
            rows = ((t > args.skip) & (since[:, i] >= start)
                    & (since[:, i] < start + args.bin))
            if rows.sum() < 5:
                continue
            s = slip[rows, i, :2]
            speed = np.linalg.norm(s, axis=1).mean()
            print(f"{leg:4} {start:9.3f} s  {speed:10.3f}"
                  f"  {s[:, 0].mean():+8.3f} {s[:, 1].mean():+8.3f}"
                  f"        {depth[rows, i].mean():.3f}")


if __name__ == "__main__":
    main()
