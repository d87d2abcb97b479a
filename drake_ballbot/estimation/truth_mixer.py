"""TruthMixer: the estimate with chosen parts replaced by the plant's
values (`estimation.use_truth`), to find which estimate breaks a run.

The controller reads the estimator's robot_state and ball_state; this
system sits between them and passes them through, except the parts named
in `parts`, which it takes from the plant.  The logs keep the estimator's
own output (estimated_robot_state, estimated_ball_state), so the
estimation errors in summary.json stay the estimator's.  With every part
the controller runs on the true state while the estimator runs beside it
on the same trajectory: a fixed trajectory on which estimators can be
compared error for error.

Parts (the plant's layouts: robot [q_WB (4), p_WB (3), joints (12),
w_WB (3, W), v_WB (3, W), joint rates (12)], ball [q_WC, p_WC, w_WC,
v_WC]):
    orientation, angular_velocity, trunk_position, trunk_velocity;
    ball_position, ball_velocity, ball_angular_velocity.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.core.layouts import (
    BALL_STATE_SIZE,
    ROBOT_STATE_SIZE,
    X_ANGULAR,
    X_LINEAR,
)
from drake_ballbot.scenario.schema import BALL_TRUTH_PARTS, ROBOT_TRUTH_PARTS

# The floating base's rows of the plant's layouts: positions from 0,
# velocities from NQ (the robot) or 7 (the ball).
ROBOT_PARTS = {
    "orientation": slice(0, 4),
    "trunk_position": slice(4, 7),
    "angular_velocity": X_ANGULAR,
    "trunk_velocity": X_LINEAR,
}
BALL_PARTS = {
    "ball_position": slice(4, 7),
    "ball_angular_velocity": slice(7, 10),
    "ball_velocity": slice(10, 13),
}
TRUTH_PARTS = (*ROBOT_PARTS, *BALL_PARTS)
assert set(ROBOT_PARTS) == set(ROBOT_TRUTH_PARTS)
assert set(BALL_PARTS) == set(BALL_TRUTH_PARTS)


def mix(estimate, truth, parts, layout):
    """`estimate` with the slices of `layout` named in `parts` taken from
    `truth`."""
    mixed = np.array(estimate, dtype=float, copy=True)
    for name in parts:
        if name in layout:
            rows = layout[name]
            mixed[rows] = truth[rows]
    return mixed


class TruthMixer(LeafSystem):
    """Input ports:
        estimated_robot_state (37), true_robot_state (37);
        estimated_ball_state (13), true_ball_state (13) (with a ball only).
    Output ports:
        robot_state (37), ball_state (13, with a ball only): the estimate,
            the named parts the plant's.

    Args:
        parts: names from TRUTH_PARTS.
        has_ball: whether the ball ports exist.
    """

    def __init__(self, parts, *, has_ball):
        super().__init__()
        unknown = sorted(set(parts) - set(TRUTH_PARTS))
        if unknown:
            raise ValueError(f"unknown parts {unknown} (allowed: "
                             f"{', '.join(TRUTH_PARTS)})")
        self.parts = tuple(parts)
        self._robot = (
            self.DeclareVectorInputPort("estimated_robot_state",
                                        ROBOT_STATE_SIZE),
            self.DeclareVectorInputPort("true_robot_state",
                                        ROBOT_STATE_SIZE))
        self.DeclareVectorOutputPort(
            "robot_state", ROBOT_STATE_SIZE,
            lambda context, output: self._calc(context, output,
                                               self._robot, ROBOT_PARTS))
        if has_ball:
            self._ball = (
                self.DeclareVectorInputPort("estimated_ball_state",
                                            BALL_STATE_SIZE),
                self.DeclareVectorInputPort("true_ball_state",
                                            BALL_STATE_SIZE))
            self.DeclareVectorOutputPort(
                "ball_state", BALL_STATE_SIZE,
                lambda context, output: self._calc(context, output,
                                                   self._ball, BALL_PARTS))

    def _calc(self, context, output: BasicVector, ports, layout):
        estimate, truth = (port.Eval(context) for port in ports)
        output.SetFromVector(mix(estimate, truth, self.parts, layout))
