"""Kernels: the gait's contact schedule (control/feet/gait.py) in one call.

Leg i is in stance at cycle phase phi = (t - start) / cycle when
(phi - offset_i) mod 1 < duration_i; before `start` every foot stands.
"""

import numpy as np

from drake_ballbot.core import jit


@jit.kernel(jit.F8, jit.F8, jit.F8, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            jit.F8_1D)
def schedule(t, start, cycle, offsets, durations, swing_fractions,
             swing_time):
    """(contact, phase, time_to_touchdown) (4 each) at t: 1.0 for a leg in
    stance (else 0.0), its progress 0..1 through its current stance or
    swing, and the seconds to its next touch-down (0 in stance)."""
    contact = np.ones(4)
    phase = np.zeros(4)
    time_to_touchdown = np.zeros(4)
    if t < start:
        return contact, phase, time_to_touchdown
    cycles = (t - start) / cycle
    for i in range(4):
        # The leg's phase in its own cycle, from its touch-down.
        leg_phase = np.mod(cycles - offsets[i], 1.0)
        if leg_phase < durations[i]:
            phase[i] = leg_phase / durations[i]
        else:
            contact[i] = 0.0
            phase[i] = (leg_phase - durations[i]) / swing_fractions[i]
            time_to_touchdown[i] = (1.0 - phase[i]) * swing_time[i]
    return contact, phase, time_to_touchdown


@jit.kernel(jit.F8_1D, jit.F8, jit.F8, jit.F8_1D, jit.F8_1D)
def contact_at(times, start, cycle, offsets, durations):
    """Contact (1.0 / 0.0) of each leg at each of `times` (n), (n x 4)."""
    n = times.shape[0]
    table = np.ones((n, 4))
    for k in range(n):
        if times[k] < start:
            continue
        cycles = (times[k] - start) / cycle
        for i in range(4):
            if not np.mod(cycles - offsets[i], 1.0) < durations[i]:
                table[k, i] = 0.0
    return table


@jit.kernel(jit.F8, jit.F8, jit.F8, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            jit.F8_1D, jit.F8_1D)
def scheduler_tick(t, start, cycle, offsets, durations, swing_fractions,
                   swing_time, sample_offsets):
    """The GaitScheduler's outputs at the tick t: contact (4), phase (4),
    and the contact table (4 * horizon, row-major (horizon, 4)) sampled at
    t + sample_offsets."""
    contact, phase, _ = schedule(t, start, cycle, offsets, durations,
                                 swing_fractions, swing_time)
    table = contact_at(t + sample_offsets, start, cycle, offsets, durations)
    return contact, phase, table.ravel()
