"""Timing of a ball scenario (ball_circle by default): real-time factor, MPC
solve and WBIC tick times, and where the wall time goes.

    python benchmarks/ball_timing.py [--scenario NAME] [--duration S]
                                     [--set KEY=VALUE ...]

Prints figures; asserts nothing (speed targets are read by people, not by
tests).  Run it with nothing else running.  Where the time goes, all from
the same closed-loop run but logging:
  * each controller system's own computation, from its update's timer
    (core/ticks.py `counted`; MPC and WBIC also report their solve and
    tick times without their inputs, as in the summary);
  * the fall monitor's checks, with the contact results they read (timed
    the same way);
  * logging, as the difference with the mean of two runs, one before and
    one after, that log once per simulated second instead of every
    `output.log_period` (their spread shows the machine's drift, which
    this difference cannot tell from logging);
  * the plant and the framework (event dispatch, port evaluation): the
    rest of the wall time.
The plant's own step is measured in the same closed-loop run
(`sampled_run`): over windows around the odd milliseconds, which hold one
plant step and no other event, less what an empty window costs.  The stand
controller's run of the same scene is printed for comparison only: there
the robot falls off the ball, and a fallen robot's contacts cost the plant
less than a trotting one's.

Per control tick (from the same run, the systems' update timers with
core/ticks.RECORD_CALLS): the 500 Hz systems' compute summed per tick,
p50 / p99 / max, on ticks without an MPC solve and, apart, on ticks with
one (MPC included); the MPC's update per solve.  Against the plant: the
controller's compute as a fraction of the plant's step cost, and the plant
step's share of the closed loop's wall time, both per simulated second of
this invocation.  benchmarks/flat_trot_timing.py runs the same on flat
ground.
"""

import argparse
import logging
from pathlib import Path
import sys
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_ballbot.control.signals import MpcDiagnostics, WbicDiagnostics
from drake_ballbot.core import ticks
from drake_ballbot.run.metrics import unique_events
from drake_ballbot.run.simulation import build_simulation
from drake_ballbot.scenario import load_scenario
from drake_ballbot.world import stance

ROOT = Path(__file__).resolve().parent.parent
PARTS = ("gait", "reference", "footholds", "mpc", "swing", "wbic")
TICK_PARTS = ("gait", "reference", "footholds", "swing", "wbic")  # 500 Hz


def scenario_path(name):
    """A scenario file: a path, or a name in diagrams/."""
    path = Path(name)
    return path if path.suffix else ROOT / "diagrams" / f"{name}.yaml"


def per_tick_seconds(systems, period):
    """({tick index: seconds of the 500 Hz systems}, {tick index: seconds of
    the MPC}) from the systems' call logs; tick 0 (initialization) is left
    out."""
    def by_tick(names):
        totals = {}
        for name in names:
            for t, seconds in getattr(systems.get(name), "call_log", ()):
                tick = round(ticks.tick_time(t, period) / period)
                if tick > 0:
                    totals[tick] = totals.get(tick, 0.0) + seconds
        return totals
    return by_tick(TICK_PARTS), by_tick(("mpc",))


def print_mpc_split(mpc):
    """Per solve: the MPC's own Python and kernels, Drake's parsing and
    result handling, OSQP's set-up (redone by Drake at every Solve) and
    OSQP's iterations."""
    timing = getattr(mpc, "solve_timing", None)
    if timing is None:
        return
    t = timing()
    if not t["solves"]:
        return
    parts = [("data (horizon, QP numbers, plan)", t["data"]),
             ("Drake's parse and result", t["drake_parse"]),
             ("OSQP set-up", t["osqp_setup"]),
             ("OSQP iterations", t["osqp_solve"])]
    per_solve = 1e3 * t["total"] / t["solves"]
    print(f"  MPC solve, mean {per_solve:.3f} ms over {t['solves']} solves "
          f"({t['iterations'] / t['solves']:.0f} OSQP iterations each):")
    for name, seconds in parts:
        print(f"    {name:<44} {1e3 * seconds / t['solves']:6.3f} ms  "
              f"{100 * seconds / t['total']:5.1f} %")


def print_tick_figures(systems, period):
    """The per-tick distribution lines; returns nothing."""
    tick_totals, mpc_totals = per_tick_seconds(systems, period)
    plain = [s for k, s in tick_totals.items() if k not in mpc_totals]
    with_mpc = [s + mpc_totals[k] for k, s in tick_totals.items()
                if k in mpc_totals]

    def line(name, seconds):
        ms = 1e3 * np.asarray(seconds)
        if ms.size == 0:
            return
        print(f"    {name:<44} p50 {np.percentile(ms, 50):6.3f}  p99 "
              f"{np.percentile(ms, 99):6.3f}  max {ms.max():6.3f} ms  "
              f"({ms.size})")
    print(f"  controller compute per {1e3 * period:.0f} ms tick:")
    line("500 Hz systems, ticks without an MPC solve", plain)
    line("whole tick, ticks with an MPC solve", with_mpc)
    line("MPC update alone, per solve", list(mpc_totals.values()))


def simulator_for(scenario):
    """(Simulation, Simulator) of `scenario`, at its initial state."""
    sim = build_simulation(scenario)
    simulator = Simulator(sim.diagram)
    stance.set_initial_state(
        sim.scene, sim.scene.plant.GetMyMutableContextFromRoot(
            simulator.get_mutable_context()))
    return sim, simulator


def timed_run(scenario, duration):
    """(wall seconds, Simulation, simulator context) of one run."""
    sim, simulator = simulator_for(scenario)
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - start
    return wall, sim, simulator.get_mutable_context()


def sampled_run(scenario, duration, start=1.0):
    """(wall, Simulation, context, plant step costs) of one run whose
    plant steps at the odd milliseconds after `start` are timed in the
    run itself, so that the plant's step cost and the closed loop's wall
    time come from the same moments of a machine whose speed drifts.

    From `start` the run advances in windows: around each odd millisecond
    (the control ticks are at even ones; windows with a logger or monitor
    event are not kept), then an empty window, then to just before the next
    tick's first staged update.  The empty windows measure what a window
    costs by itself (the call into the simulator): it is taken off each
    plant step, and the wall time is given less the windows' own cost."""
    sim, simulator = simulator_for(scenario)
    tick = scenario.controller.wbic.period
    step = scenario.plant.time_step
    quiet_periods = (scenario.output.log_period, scenario.fall.check_period)
    steps, empty = [], []
    begin_run = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(start)
    t, windows = start, 0
    while t + tick <= duration + 1e-9:
        plant_time = t + step
        simulator.AdvanceTo(plant_time - step / 2)
        begin = time.perf_counter()
        simulator.AdvanceTo(plant_time + step / 2)
        middle = time.perf_counter()
        simulator.AdvanceTo(plant_time + 0.6 * step)
        end = time.perf_counter()
        simulator.AdvanceTo(t + tick - step / 20)
        windows += 4
        empty.append(end - middle)
        if all(abs(plant_time / p - round(plant_time / p)) > 1e-6
               for p in quiet_periods):
            steps.append(middle - begin)
        t += tick
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - begin_run
    window_cost = float(np.mean(empty)) if empty else 0.0
    return (wall - windows * window_cost, sim, simulator.get_mutable_context(),
            np.asarray(steps) - window_cost)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="ball_circle")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--set", dest="overrides", action="append",
                        default=[])
    args = parser.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.ERROR)
    path = scenario_path(args.scenario)
    base = ["output.replay=false"] + args.overrides

    scenario = load_scenario(path, base)
    quiet = load_scenario(path, base + ["output.log_period=1.0"])
    # The runs logging once a second bracket the measured one: their
    # difference says how much the machine drifted meanwhile.
    quiet_walls = [sampled_run(quiet, args.duration)[0]]
    ticks.RECORD_CALLS = True
    wall, sim, context, step_costs = sampled_run(scenario, args.duration)
    ticks.RECORD_CALLS = False
    quiet_walls.append(sampled_run(quiet, args.duration)[0])
    systems = sim.controller.systems
    log = {name: logger.FindLog(context).data().T
           for name, logger in sim.loggers.items()}
    mpc = unique_events(log["mpc_diagnostics"], "solves", "solve_ms",
                        list(MpcDiagnostics._fields))
    wbic = unique_events(log["wbic_diagnostics"], "ticks", "tick_ms",
                         list(WbicDiagnostics._fields))
    status = sim.monitor.get_output_port().Eval(
        sim.monitor.GetMyContextFromRoot(context))

    stand = load_scenario(path, base + ["controller.kind=stand",
                                        "output.log_period=1.0"])
    stand_wall, _, stand_context = timed_run(stand, args.duration)
    stand_note = ("robot off the ball" if scenario.ball is not None
                  else "standing")

    step_p50, step_mean = np.median(step_costs), np.mean(step_costs)
    steps_per_second = 1.0 / scenario.plant.time_step

    simulated = context.get_time()
    print(f"scenario {scenario.name}, {simulated:.1f} s simulated"
          f"{' (FELL at %.2f s)' % status[1] if status[0] > 0 else ''}")
    print(f"  real-time factor        {simulated / wall:.2f}  "
          f"(wall {wall:.2f} s, less the plant step sampling's own cost)")
    print(f"  MPC solve  p50 / p95    {np.percentile(mpc, 50):.2f} / "
          f"{np.percentile(mpc, 95):.2f} ms  ({mpc.size} sampled)")
    print(f"  WBIC tick  p50 / p95    {np.percentile(wbic, 50):.2f} / "
          f"{np.percentile(wbic, 95):.2f} ms  ({wbic.size} sampled)")
    shares = [(f"controller: {part}", systems[part].compute_seconds)
              for part in PARTS
              if hasattr(systems.get(part), "compute_seconds")]
    qp = getattr(systems.get("footholds"), "qp_seconds", 0.0)
    controller = sum(seconds for _, seconds in shares)
    if qp:
        # Inside the footholds' time already: shown, not added again.
        shares.append(("  of which foot placement QP", qp))
    logging_seconds = max(wall - float(np.mean(quiet_walls)), 0.0)
    monitor = getattr(sim.monitor, "compute_seconds", 0.0)
    others = [("fall monitor (with the contact results it reads)", monitor),
              ("logging (against runs logging every 1 s)", logging_seconds)]
    plant = wall - controller - sum(seconds for _, seconds in others)
    shares += others + [("plant and framework (the rest)", plant)]
    print(f"  share of wall time (the runs logging every 1 s took "
          f"{quiet_walls[0]:.2f} s before and {quiet_walls[1]:.2f} s after"
          f" this one):")
    for name, seconds in shares:
        share = 100 * seconds / wall
        print(f"    {name:<50} {seconds:7.2f} s  {share:5.1f} %")
    print(f"  controller compute per simulated second  "
          f"{controller / simulated:.3f} s")
    print(f"  plant and framework per simulated second {plant / simulated:.3f}"
          f" s")
    plant_per_second = step_mean * steps_per_second
    print(f"  plant step in the closed loop           p50 {1e3 * step_p50:.3f}"
          f" ms, mean {1e3 * step_mean:.3f} ms: "
          f"{plant_per_second:.3f} s per simulated second")
    print(f"  controller compute / plant step cost     "
          f"{controller / simulated / plant_per_second:.2f}")
    print(f"  plant step's share of the wall time      "
          f"{100 * plant_per_second * simulated / wall:.1f} %")
    print_tick_figures(systems, scenario.controller.wbic.period)
    print_mpc_split(systems.get("mpc"))
    print(f"  stand-controller run ({stand_note}) "
          f"{stand_wall / stand_context.get_time():.3f} s per simulated "
          f"second")
    return 0


if __name__ == "__main__":
    sys.exit(main())
