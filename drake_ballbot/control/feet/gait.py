"""Offset/duration gaits and the GaitScheduler LeafSystem.

A gait is, per leg (FR, FL, HR, HL), an offset and a stance duration, both as
fractions of the gait cycle (MIT Cheetah-Software `OffsetDurationGait`, 10
segments of 26 ms).  Leg i is in stance at cycle phase phi when
(phi - offset_i) mod 1 < duration_i.

The schedule is asked for several times per 2 ms control tick (the
scheduler, the foothold planner, the estimator), so a Gait keeps its tables
as arrays and each query is one compiled call (gait_kernels.py).
"""

import dataclasses as dc

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.feet import gait_kernels
from drake_ballbot.core.ticks import (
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

    def __post_init__(self):
        # The tables as arrays, once (the fields are frozen): offsets,
        # stance fractions, the swing fractions that divide a swing's
        # progress (1 for a leg that never swings, whose swing never
        # comes), and the swing durations (s).
        durations = np.array(self.durations, dtype=float)
        for name, value in (
                ("_offsets", np.array(self.offsets, dtype=float)),
                ("_durations", durations),
                ("_swing_fractions",
                 np.where(durations < 1.0, 1.0 - durations, 1.0)),
                ("_swing_time", (1.0 - durations) * self.cycle)):
            object.__setattr__(self, name, value)

    @property
    def stance_time(self):
        """Stance duration of each leg (s), shape (4,)."""
        return self._durations * self.cycle

    @property
    def swing_time(self):
        """Swing duration of each leg (s); 0 for a leg that never swings."""
        return self._swing_time.copy()

    def kernel_arguments(self):
        """(start, cycle, offsets, stance fractions, swing fractions, swing
        durations): the gait as gait_kernels' functions take it."""
        return (float(self.start), float(self.cycle), self._offsets,
                self._durations, self._swing_fractions, self._swing_time)

    def schedule(self, t):
        """(in_stance (4, bool), phase (4)) at time t: which legs are
        scheduled in stance, and the progress (0..1) of each through its
        current stance or swing."""
        contact, phase, _ = self.contact_phase_touchdown(t)
        return contact > 0.5, phase

    def contact_phase_touchdown(self, t):
        """(contact (4, 1.0 in stance), phase (4), time to touch-down (4))
        at time t, in one compiled call."""
        return gait_kernels.schedule(float(t), *self.kernel_arguments())

    def contact(self, t):
        """1.0 for legs scheduled in stance at time t, else 0.0."""
        return self.schedule(t)[0].astype(float)

    def phase(self, t):
        """Progress (0..1) through the current stance or swing of each leg."""
        return self.schedule(t)[1]

    def time_to_touchdown(self, t):
        """Seconds until each leg's next touch-down (0 for a leg in stance)."""
        return self.contact_phase_touchdown(t)[2]

    def contact_table(self, t, horizon, dt):
        """Contact of each leg over the MPC horizon, shape (horizon, 4).

        Step k covers [t + k dt, t + (k+1) dt]; its contact is sampled at the
        middle of that interval.
        """
        return self.contact_at(t + (np.arange(horizon) + 0.5) * dt)

    def contact_at(self, times):
        """Contact of each leg at each of `times` (n), shape (n, 4); every
        foot stands before the start."""
        return gait_kernels.contact_at(
            np.array(times, dtype=float), self.start, self.cycle,
            self._offsets, self._durations)

    def scheduler_outputs(self, t, sample_offsets):
        """(contact (4), phase (4), contact table at t + sample_offsets
        (4 n, row-major)) at the tick t, in one compiled call."""
        return gait_kernels.scheduler_tick(
            float(t), self.start, self.cycle, self._offsets, self._durations,
            self._swing_fractions, self._swing_time, sample_offsets)


class GaitScheduler(LeafSystem):
    """Publishes the contact schedule, once per control tick, for the tick's
    time (core/ticks.py).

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
        # The table's sample times after the tick's (contact_table).
        self._sample_offsets = (np.arange(horizon) + 0.5) * dt
        self._held = {name: self.DeclareDiscreteState(size) for name, size in
                      (("contact", 4), ("phase", 4),
                       ("contact_table", 4 * horizon))}
        # In the order of Gait.scheduler_outputs.
        self._indices = [self._held[name] for name in
                         ("contact", "phase", "contact_table")]
        declare_staged_update(self, period, "gait", self._update)
        for name, index in self._held.items():
            self.DeclareStateOutputPort(name, index)

    @counted
    def _update(self, context, discrete_state):
        t = tick_time(context.get_time(), self._period)
        for index, value in zip(self._indices, self.gait.scheduler_outputs(
                t, self._sample_offsets)):
            discrete_state.set_value(index, value)
