"""The gait's kernels (control/feet/gait_kernels.py) against the
offset/duration definition evaluated leg by leg in plain Python, on random gait
tables, start times and query times: leg i is in stance at cycle phase
phi = (t - start) / cycle when (phi - offset_i) mod 1 < duration_i, its
phase is its progress through that stance or swing, and the time to
touch-down is the rest of its swing; before the start every foot stands."""

import numpy as np

from drake_ballbot.control.feet import gait_kernels
from drake_ballbot.control.feet.gait import Gait, GaitScheduler


def _random_gait(rng):
    durations = tuple(rng.uniform(0.2, 0.8, size=4).tolist())
    offsets = tuple(rng.uniform(0.0, 1.0, size=4).tolist())
    return Gait("random", float(rng.uniform(0.2, 0.5)), offsets, durations,
                float(rng.uniform(0.0, 0.5)))


def _plain(gait, t):
    """(contact, phase, time to touch-down) of each leg, leg by leg."""
    contact, phase, touchdown = [], [], []
    for offset, duration in zip(gait.offsets, gait.durations):
        if t < gait.start:
            contact.append(1.0)
            phase.append(0.0)
            touchdown.append(0.0)
            continue
        leg_phase = ((t - gait.start) / gait.cycle - offset) % 1.0
        if leg_phase < duration:
            contact.append(1.0)
            phase.append(leg_phase / duration)
            touchdown.append(0.0)
        else:
            swing = (leg_phase - duration) / (1.0 - duration)
            contact.append(0.0)
            phase.append(swing)
            touchdown.append((1.0 - swing) * (1.0 - duration) * gait.cycle)
    return np.array(contact), np.array(phase), np.array(touchdown)


def test_schedule_is_the_offset_duration_definition():
    rng = np.random.default_rng(21)
    for _ in range(20):
        gait = _random_gait(rng)
        for t in rng.uniform(0.0, 3.0, size=50):
            got = gait_kernels.schedule(t, *gait.kernel_arguments())
            for value, expected in zip(got, _plain(gait, t)):
                np.testing.assert_allclose(value, expected, rtol=1e-12,
                                           atol=1e-12)


def test_contact_table_is_the_definition_at_each_time():
    rng = np.random.default_rng(22)
    for _ in range(20):
        gait = _random_gait(rng)
        times = np.sort(rng.uniform(0.0, 3.0, size=30))
        table = gait.contact_at(times)
        assert table.shape == (30, 4)
        for row, t in zip(table, times):
            np.testing.assert_array_equal(row, _plain(gait, t)[0])


def test_scheduler_tick_is_the_schedule_and_its_table():
    rng = np.random.default_rng(23)
    gait = _random_gait(rng)
    offsets = (np.arange(10) + 0.5) * 0.026
    for t in rng.uniform(0.0, 2.0, size=20):
        contact, phase, table = gait.scheduler_outputs(t, offsets)
        expected = _plain(gait, t)
        np.testing.assert_allclose(contact, expected[0])
        np.testing.assert_allclose(phase, expected[1], rtol=1e-12,
                                   atol=1e-12)
        np.testing.assert_array_equal(
            table, np.concatenate([_plain(gait, t + dt)[0]
                                   for dt in offsets]))


def test_scheduler_outputs_through_its_ports():
    gait = Gait.named("bound", 0.3, start=0.1)
    scheduler = GaitScheduler(gait, horizon=10, dt=0.03, period=0.002)
    context = scheduler.CreateDefaultContext()
    t = 0.4 + 0.002 * 7
    context.SetTime(t - 1e-5)
    context.SetDiscreteState(
        scheduler.EvalUniquePeriodicDiscreteUpdate(context))
    contact, phase, _ = _plain(gait, t)
    np.testing.assert_array_equal(
        scheduler.GetOutputPort("contact").Eval(context), contact)
    np.testing.assert_allclose(
        scheduler.GetOutputPort("phase").Eval(context), phase, atol=1e-12)
    table = scheduler.GetOutputPort("contact_table").Eval(context)
    np.testing.assert_array_equal(
        table, np.concatenate([_plain(gait, t + (k + 0.5) * 0.03)[0]
                               for k in range(10)]))
