"""Offset/duration gaits and the GaitScheduler LeafSystem.

A gait is, per leg (FR, FL, HR, HL), an offset and a stance duration, both as
fractions of the gait cycle (MIT Cheetah-Software `OffsetDurationGait`, 10
segments of 26 ms).  Leg i is in stance at cycle phase phi when
(phi - offset_i) mod 1 < duration_i.
"""

import dataclasses as dc

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.ticks import (
    counted,
    declare_staged_update,
    tick_time,
)

# name: (offsets, stance durations), fractions of the cycle.
GAIT_TABLES = {
    "stand": ((0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0)),
    "trot": ((0.0, 0.5, 0.5, 0.0), (0.5, 0.5, 0.5, 0.5)),
    "bound": ((0.5, 0.5, 0.0, 0.0), (0.4, 0.4, 0.4, 0.4)),
    "pronk": ((0.0, 0.0, 0.0, 0.0), (0.4, 0.4, 0.4, 0.4)),
    "pace": ((0.5, 0.0, 0.5, 0.0), (0.5, 0.5, 0.5, 0.5)),
}


@dc.dataclass(frozen=True)
class Gait:
    """A periodic contact schedule; before `start` every foot stands."""
    name: str
    cycle: float
    offsets: tuple
    durations: tuple
    start: float = 0.0

    @classmethod
    def named(cls, name, cycle=0.26, start=0.0):
        offsets, durations = GAIT_TABLES[name]
        return cls(name, cycle, offsets, durations, start)

    @property
    def stance_time(self):
        """Stance duration of each leg (s), shape (4,)."""
        return np.asarray(self.durations) * self.cycle

    @property
    def swing_time(self):
        """Swing duration of each leg (s); 0 for a leg that never swings."""
        return (1.0 - np.asarray(self.durations)) * self.cycle

    def _leg_phase(self, t):
        """Phase of each leg inside its own cycle, relative to touch-down."""
        phi = (t - self.start) / self.cycle
        return np.mod(phi - np.asarray(self.offsets), 1.0)

    def contact(self, t):
        """1.0 for legs scheduled in stance at time t, else 0.0."""
        if t < self.start:
            return np.ones(4)
        return (self._leg_phase(t) < np.asarray(self.durations)).astype(float)

    def phase(self, t):
        """Progress (0..1) through the current stance or swing of each leg."""
        if t < self.start:
            return np.zeros(4)
        leg_phase = self._leg_phase(t)
        durations = np.asarray(self.durations)
        in_stance = leg_phase < durations
        stance_progress = leg_phase / durations
        swing_len = np.where(durations < 1.0, 1.0 - durations, 1.0)
        swing_progress = (leg_phase - durations) / swing_len
        return np.where(in_stance, stance_progress, swing_progress)

    def time_to_touchdown(self, t):
        """Seconds until each leg's next touch-down (0 for a leg in stance)."""
        contact = self.contact(t)
        remaining = (1.0 - self.phase(t)) * self.swing_time
        return np.where(contact > 0, 0.0, remaining)

    def contact_table(self, t, horizon, dt):
        """Contact of each leg over the MPC horizon, shape (horizon, 4).

        Step k covers [t + k dt, t + (k+1) dt]; its contact is sampled at the
        middle of that interval.
        """
        times = t + (np.arange(horizon) + 0.5) * dt
        phi = (times[:, None] - self.start) / self.cycle
        leg_phase = np.mod(phi - np.asarray(self.offsets), 1.0)
        table = (leg_phase < np.asarray(self.durations)).astype(float)
        table[times < self.start] = 1.0
        return table


class GaitScheduler(LeafSystem):
    """Publishes the contact schedule, once per control tick, for the tick's
    time (control/ticks.py).

    Output ports (held):
        contact (4): 1 for a leg scheduled in stance, else 0.
        phase (4): progress 0..1 through the current stance or swing.
        contact_table (4 * horizon): row-major (horizon, 4) table of the
            scheduled contacts over the MPC horizon.
    """

    def __init__(self, gait, horizon, dt, period=0.002):
        super().__init__()
        self.gait = gait
        self._horizon = horizon
        self._dt = dt
        self._period = period
        self._held = {name: self.DeclareDiscreteState(size) for name, size in
                      (("contact", 4), ("phase", 4),
                       ("contact_table", 4 * horizon))}
        declare_staged_update(self, period, "gait", self._update)
        for name, index in self._held.items():
            self.DeclareStateOutputPort(name, index)

    @counted
    def _update(self, context, discrete_state):
        t = tick_time(context.get_time(), self._period)
        for name, value in (
                ("contact", self.gait.contact(t)),
                ("phase", self.gait.phase(t)),
                ("contact_table", self.gait.contact_table(
                    t, self._horizon, self._dt).ravel())):
            discrete_state.set_value(self._held[name], value)
