"""MpcProblem's plans on QPs captured from closed-loop runs (ball_circle,
ball_bound, flat_trot: tests/data/mpc_captured_qps.npz, their inputs and
the plans the program gave before its numbers came from the compiled
kernels, at this change's first commit) against today's."""

import dataclasses as dc
from pathlib import Path

import numpy as np
import pytest

from drake_ballbot.control.mpc.mpc import MpcProblem
from drake_ballbot.scenario import MpcConfig

CAPTURED = Path(__file__).parent / "data" / "mpc_captured_qps.npz"


def _captured():
    data = np.load(CAPTURED)
    for m in range(int(data["count"])):
        yield {key[len(f"{m}_"):]: data[key] for key in data.files
               if key.startswith(f"{m}_")}


@pytest.mark.parametrize("problem", list(_captured()),
                         ids=lambda p: f"{int(p['contact'].sum())}-stance")
def test_captured_qps_plan_as_before(problem):
    """Plans of QPs captured in ball_circle, ball_bound and flat_trot runs,
    against the plans the program gave before its numbers came from the
    kernels (the first commit of this change; OSQP then ran 50 iterations
    on each): equal to far below OSQP's tolerance."""
    p = problem
    config = dc.replace(MpcConfig(), mu=float(p["mu"]))
    force_reference = (None if np.isnan(p["force_reference"]).any()
                       else p["force_reference"])
    ball_torque = ((p["r_b"], p["tau_ref"], float(p["w_tau"]))
                   if p["w_tau"] > 0 else None)
    guess = (None if np.isnan(p["initial_guess"]).any()
             else p["initial_guess"])
    plan, result = MpcProblem(config).solve(
        p["x0"], p["x_ref"], p["lever_arms"], p["contact"], p["normals"],
        force_reference=force_reference,
        force_reference_weight=float(p["force_reference_weight"]),
        ball_torque=ball_torque, initial_guess=guess)
    assert plan is not None and result.is_success()
    np.testing.assert_allclose(plan, p["plan_before"], rtol=0, atol=1e-4)
