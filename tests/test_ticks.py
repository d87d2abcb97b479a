"""Once per tick (core/ticks.py): over a short closed-loop run on the
ball and on flat ground, every 500 Hz controller system computes its
outputs exactly once per control tick (plus once at initialization), the
MPC once per MPC step, whatever reads their outputs and however often the
plant steps; the fall monitor checks once per check period and the contact
reporter summarizes the contact results only when its readers (the
monitor's checks, the log's samples) ask, once for all its outputs, never
per plant step; and the staged updates come in the order of the data
flow, each before the tick it computes for."""

import functools

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_ballbot.core import ticks
from drake_ballbot.core.ticks import (
    STAGES,
    STAGE_LEAD,
    stage_offset,
    tick_time,
)
from drake_ballbot.run.simulation import build_simulation
from drake_ballbot.scenario import load_scenario
from drake_ballbot.world import stance

from conftest import DIAGRAMS

DURATION = 0.3


@functools.lru_cache(maxsize=None)
def _run(name):
    scenario = load_scenario(DIAGRAMS / f"{name}.yaml",
                             ["output.replay=false"])
    sim = build_simulation(scenario)
    simulator = Simulator(sim.diagram)
    context = simulator.get_mutable_context()
    stance.set_initial_state(
        sim.scene, sim.scene.plant.GetMyMutableContextFromRoot(context))
    ticks.RECORD_CALLS = True    # the contact reporter's times
    try:
        simulator.Initialize()
        simulator.AdvanceTo(DURATION)
    finally:
        ticks.RECORD_CALLS = False
    return scenario, sim


@pytest.mark.parametrize("name", ["ball_hold", "flat_trot"])
def test_each_system_computes_once_per_tick(name):
    scenario, sim = _run(name)
    systems = sim.controller.systems
    period = scenario.controller.wbic.period
    ticks = int(round(DURATION / period))
    for part in ("gait", "reference", "footholds", "swing", "wbic"):
        # One initialization plus one update per tick.
        assert systems[part].evaluations == ticks + 1, part
    mpc_period = scenario.controller.mpc.period
    assert systems["mpc"].evaluations == int(np.ceil(DURATION / mpc_period)
                                             ) + 1


def _multiples(period, duration, last=True):
    """The multiples of `period` in [0, duration] ([0, duration) without
    `last`), in microseconds."""
    count = int(np.floor(duration / period + 1e-9)) + 1
    times = {round(k * period * 1e6) for k in range(count)}
    return times if last else times - {round(duration * 1e6)}


@pytest.mark.parametrize("name", ["ball_hold", "flat_trot"])
def test_monitor_and_contact_reporter_only_when_read(name):
    scenario, sim = _run(name)
    # The discrete updates due at the run's end time come with the next
    # step (as the controller's ticks).
    checks = _multiples(scenario.fall.check_period, DURATION, last=False)
    assert sim.monitor.evaluations == len(checks)
    # Read by the monitor's checks and the log's samples (three outputs,
    # one summary): at most once per check and per sample (at a time with
    # both, the log samples at the end of the step and the check comes
    # with the next one, after the simulator has set the time again).
    samples = _multiples(scenario.output.log_period, DURATION)
    reporter = sim.diagram.GetSubsystemByName("contact_forces")
    steps = int(round(DURATION / scenario.plant.time_step))
    assert 0 < reporter.evaluations <= len(samples) + len(checks) < steps
    times = {round(t * 1e6) for t, _ in reporter.call_log}
    assert times <= samples | checks


def test_stages_run_in_data_flow_order_before_their_tick():
    period = 0.002
    offsets = {stage: stage_offset(period, stage) for stage in STAGES}
    assert offsets["wbic"] == 0.0
    order = sorted(("gait", "reference", "footholds", "swing"),
                   key=offsets.get)
    assert order == ["gait", "reference", "footholds", "swing"]
    # All within the last millisecond's plant step, before the tick.
    assert min(offsets[s] for s in order) > period - 1e-3
    for stage in order:
        t = 5 * period + offsets[stage]
        assert tick_time(t, period) == pytest.approx(6 * period)
    assert tick_time(0.0, period) == 0.0
    assert STAGE_LEAD * max(STAGES.values()) < 1e-4
