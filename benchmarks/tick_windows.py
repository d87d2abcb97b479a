"""Where a control tick's wall time goes in the closed loop, beyond the
controller's own compute: the window holding the staged updates before a
tick (gait, reference, footholds, swing), the window holding the tick (the
WBIC, the MPC on its ticks, the even plant step) and an odd plant step
alone, each against the systems' own counted compute in it.

    python benchmarks/tick_windows.py [--scenario NAME] [--ticks N]

Logging once a second (output.log_period=1.0) so that the windows hold no
logger event.  Prints figures; asserts nothing.
"""

import argparse
import logging
import sys
import time

import numpy as np

from ball_timing import scenario_path, simulator_for
from drake_ballbot.scenario import load_scenario


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="ball_circle")
    parser.add_argument("--ticks", type=int, default=600)
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)
    scenario = load_scenario(scenario_path(args.scenario),
                             ["output.replay=false", "output.log_period=1.0"])
    sim, simulator = simulator_for(scenario)
    systems = sim.controller.systems.values()
    tick = scenario.controller.wbic.period
    step = scenario.plant.time_step

    def counted():
        return sum(getattr(s, "compute_seconds", 0.0) for s in systems)

    def timed(until):
        compute, wall = counted(), time.perf_counter()
        simulator.AdvanceTo(until)
        return time.perf_counter() - wall, counted() - compute

    simulator.Initialize()
    start = 1.0
    simulator.AdvanceTo(start - step / 2)
    staged, ticked, odd = [], [], []
    for k in range(args.ticks):
        t = start + tick * k
        staged.append(timed(t - step / 200))  # the last stage leads by 1e-5 s
        ticked.append(timed(t + step / 2))
        odd.append(timed(t + 1.5 * step))

    def line(name, samples):
        wall, compute = 1e3 * np.asarray(samples).T
        print(f"  {name:<44} wall {wall.mean():.3f} ms, of which the "
              f"systems' compute {compute.mean():.3f} ms")
    print(f"{scenario.name}: {args.ticks} ticks from {start} s, means")
    line("staged updates before the tick", staged)
    line("the tick (WBIC, MPC on its ticks, plant)", ticked)
    line("an odd plant step alone", odd)
    return 0


if __name__ == "__main__":
    sys.exit(main())
