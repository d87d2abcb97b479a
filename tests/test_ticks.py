"""Once per tick (control/ticks.py): over a short closed-loop run on the
ball and on flat ground, every 500 Hz controller system computes its
outputs exactly once per control tick (plus once at initialization), the
MPC once per MPC step, whatever reads their outputs and however often the
plant steps; and the staged updates come in the order of the data flow,
each before the tick it computes for."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_ballbot import scene as scene_module
from drake_ballbot.control.ticks import (
    STAGE_LEAD,
    STAGES,
    stage_offset,
    tick_time,
)
from drake_ballbot.scenario import load_scenario
from drake_ballbot.simulation import build_simulation

from conftest import DIAGRAMS

DURATION = 0.3


def _run(name):
    scenario = load_scenario(DIAGRAMS / f"{name}.yaml",
                             ["output.replay=false"])
    sim = build_simulation(scenario)
    simulator = Simulator(sim.diagram)
    context = simulator.get_mutable_context()
    scene_module.set_initial_state(
        sim.scene, sim.scene.plant.GetMyMutableContextFromRoot(context))
    simulator.Initialize()
    simulator.AdvanceTo(DURATION)
    return scenario, sim.controller.systems


@pytest.mark.parametrize("name", ["ball_hold", "flat_trot"])
def test_each_system_computes_once_per_tick(name):
    scenario, systems = _run(name)
    period = scenario.controller.wbic.period
    ticks = int(round(DURATION / period))
    for part in ("gait", "reference", "footholds", "swing", "wbic"):
        # One initialization plus one update per tick.
        assert systems[part].evaluations == ticks + 1, part
    mpc_period = scenario.controller.mpc.period
    assert systems["mpc"].evaluations == int(np.ceil(DURATION / mpc_period)
                                             ) + 1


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
