"""Timing of a ball scenario (ball_circle by default): real-time factor, MPC
solve and WBIC tick times, and where the wall time goes.

    python benchmarks/ball_timing.py [--scenario NAME] [--duration S]
                                     [--set KEY=VALUE ...]

Prints figures; asserts nothing (speed targets are read by people, not by
tests).  Run it with nothing else running.  Where the time goes:
  * each controller system's own computation, from its update's timer
    (control/ticks.py `counted`; MPC and WBIC also report their solve and
    tick times without their inputs, as in the summary);
  * the plant and the framework, from a second run of the same scene with
    the stand controller, whose Python work is negligible;
  * logging, as the difference with a third run that logs once per
    simulated second instead of every `output.log_period`;
  * the rest (the fall monitor, the contact-force reporter, event
    dispatch) is what remains.
"""

import argparse
import logging
from pathlib import Path
import sys
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_ballbot import scene as scene_module
from drake_ballbot.control.signals import MpcDiagnostics, WbicDiagnostics
from drake_ballbot.metrics import unique_events
from drake_ballbot.scenario import load_scenario
from drake_ballbot.simulation import build_simulation

ROOT = Path(__file__).resolve().parent.parent
PARTS = ("gait", "reference", "footholds", "mpc", "swing", "wbic")


def timed_run(scenario, duration):
    """(wall seconds, Simulation, simulator context) of one run."""
    sim = build_simulation(scenario)
    simulator = Simulator(sim.diagram)
    context = simulator.get_mutable_context()
    scene_module.set_initial_state(
        sim.scene, sim.scene.plant.GetMyMutableContextFromRoot(context))
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    return wall, sim, context


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="ball_circle")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--set", dest="overrides", action="append",
                        default=[])
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)
    path = ROOT / "diagrams" / f"{args.scenario}.yaml"
    base = ["output.replay=false"] + args.overrides

    scenario = load_scenario(path, base)
    wall, sim, context = timed_run(scenario, args.duration)
    systems = sim.controller.systems
    log = {name: logger.FindLog(context).data().T
           for name, logger in sim.loggers.items()}
    mpc = unique_events(log["mpc_diagnostics"], "solves", "solve_ms",
                        list(MpcDiagnostics._fields))
    wbic = unique_events(log["wbic_diagnostics"], "ticks", "tick_ms",
                         list(WbicDiagnostics._fields))
    status = sim.monitor.get_output_port().Eval(
        sim.monitor.GetMyContextFromRoot(context))

    quiet = load_scenario(path, base + ["output.log_period=1.0"])
    quiet_wall, _, _ = timed_run(quiet, args.duration)
    stand = load_scenario(path, base + ["controller.kind=stand",
                                        "output.log_period=1.0"])
    stand_wall, _, stand_context = timed_run(stand, args.duration)

    simulated = context.get_time()
    # The stand controller falls off the ball after a few seconds: the
    # plant's cost per simulated second, over the run's length.
    plant_wall = stand_wall / stand_context.get_time() * simulated
    print(f"scenario {scenario.name}, {simulated:.1f} s simulated"
          f"{' (FELL at %.2f s)' % status[1] if status[0] > 0 else ''}")
    print(f"  real-time factor        {simulated / wall:.2f}  "
          f"(wall {wall:.2f} s)")
    print(f"  MPC solve  p50 / p95    {np.percentile(mpc, 50):.2f} / "
          f"{np.percentile(mpc, 95):.2f} ms  ({mpc.size} sampled)")
    print(f"  WBIC tick  p50 / p95    {np.percentile(wbic, 50):.2f} / "
          f"{np.percentile(wbic, 95):.2f} ms  ({wbic.size} sampled)")
    shares = [(f"controller: {part}", systems[part].compute_seconds)
              for part in PARTS
              if hasattr(systems.get(part), "compute_seconds")]
    if not shares:
        # A version without per-system timers: MPC and WBIC from their
        # diagnostics (own computation, inputs excluded), the rest lumped.
        n_solves = MpcDiagnostics(log["mpc_diagnostics"][-1]).solves
        n_ticks = WbicDiagnostics(log["wbic_diagnostics"][-1]).ticks
        shares = [("controller: mpc (solve times)",
                   mpc.mean() * n_solves / 1e3),
                  ("controller: wbic (tick times)",
                   wbic.mean() * n_ticks / 1e3)]
    qp = getattr(systems.get("footholds"), "qp_seconds", 0.0)
    if qp:
        shares.append(("controller: foot placement QP", qp))
    controller = sum(seconds for _, seconds in shares)
    logging_seconds = max(wall - quiet_wall, 0.0)
    shares += [("plant and framework (stand-controller run, scaled)",
                plant_wall),
               ("logging (run logging every 1 s)", logging_seconds)]
    rest = wall - sum(seconds for _, seconds in shares)
    shares.append(("rest: monitor, contact reporter, events", rest))
    print("  share of wall time:")
    for name, seconds in shares:
        share = 100 * seconds / wall
        print(f"    {name:<46} {seconds:7.2f} s  {share:5.1f} %")
    print(f"  controller compute per simulated second  "
          f"{controller / simulated:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
