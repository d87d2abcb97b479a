"""Timing of a 10 s flat trot: real-time factor, MPC solve and WBIC tick
times, and where the wall time goes.

    python benchmarks/flat_trot_timing.py [--duration S] [--set KEY=VALUE ...]

Prints figures; asserts nothing (speed targets are read by people, not by
tests).  The MPC and WBIC times are measured inside those systems (their own
computation, inputs excluded).  The plant's share is estimated from a second
run of the same scene with the stand controller, whose Python work is
negligible, so that its wall time is the plant stepping plus the framework;
the plant's step is also measured inside the trotting closed loop
(ball_timing.plant_step: windows that hold one plant step and no other
event).
"""

import argparse
import logging
from pathlib import Path
import sys
import time

import numpy as np

from drake_ballbot.control.signals import MpcDiagnostics, WbicDiagnostics
from drake_ballbot.metrics import unique_events
from drake_ballbot.scenario import load_scenario
from drake_ballbot.simulation import simulate

from ball_timing import plant_step

ROOT = Path(__file__).resolve().parent.parent


def event_times(log, name, fields, counter, value):
    return unique_events(log[name], counter, value, list(fields))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--scenario", default=str(ROOT / "diagrams" /
                                                  "flat_trot.yaml"))
    parser.add_argument("--set", dest="overrides", action="append",
                        default=[])
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)

    scenario = load_scenario(args.scenario, args.overrides)
    result = simulate(scenario, duration=args.duration)
    s = result.summary
    mpc = event_times(result.log, "mpc_diagnostics", MpcDiagnostics._fields,
                      "solves", "solve_ms")
    wbic = event_times(result.log, "wbic_diagnostics",
                       WbicDiagnostics._fields, "ticks", "tick_ms")

    stand = load_scenario(args.scenario, args.overrides
                          + ["controller.kind=stand"])
    start = time.perf_counter()
    plant_run = simulate(stand, duration=args.duration)
    plant_wall = time.perf_counter() - start
    plant_per_second = plant_run.wall_time / max(plant_run.sim_time, 1e-9)

    wall = result.wall_time
    # The log samples every `output.log_period`; totals scale the sampled
    # mean by the systems' own event counters.
    n_solves = MpcDiagnostics(result.log["mpc_diagnostics"][-1]).solves
    n_ticks = WbicDiagnostics(result.log["wbic_diagnostics"][-1]).ticks
    mpc_total = mpc.mean() * n_solves / 1e3
    wbic_total = wbic.mean() * n_ticks / 1e3
    plant_total = plant_per_second * result.sim_time
    rest = wall - mpc_total - wbic_total - plant_total
    print(f"scenario {scenario.name}, {result.sim_time:.1f} s simulated"
          f"{' (FELL)' if result.fell else ''}")
    print(f"  real-time factor        {s['real_time_factor']:.2f}  "
          f"(wall {wall:.2f} s)")
    print(f"  MPC solve  p50 / p95    {np.percentile(mpc, 50):.2f} / "
          f"{np.percentile(mpc, 95):.2f} ms  ({int(n_solves)} solves, "
          f"{mpc.size} sampled)")
    print(f"  WBIC tick  p50 / p95    {np.percentile(wbic, 50):.2f} / "
          f"{np.percentile(wbic, 95):.2f} ms  ({int(n_ticks)} ticks, "
          f"{wbic.size} sampled)")
    print("  share of wall time:")
    for name, seconds in (("plant (stand-controller run)", plant_total),
                          ("MPC", mpc_total), ("WBIC", wbic_total),
                          ("rest: reference, footholds, swing, gait, "
                           "logging, framework", rest)):
        share = 100 * seconds / wall
        print(f"    {name:<58} {seconds:6.2f} s  {share:5.1f} %")
    step_p50, step_mean = plant_step(scenario)
    print(f"  plant step in the closed loop  p50 {1e3 * step_p50:.3f} ms, "
          f"{step_mean / scenario.plant.time_step:.3f} s per simulated "
          f"second")
    plant_rtf = plant_run.summary["real_time_factor"]
    print(f"  (stand-controller run: RTF {plant_rtf:.2f},"
          f" {plant_wall:.1f} s with set-up)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
