"""Gaits (control/feet/gait.py): the leg pairings of each gait table, phase
progress through stance and swing, the MPC contact table, time to
touch-down, the all-stance start, and the GaitScheduler's output ports."""

import numpy as np
import pytest

from drake_ballbot.control.feet.gait import GAIT_TABLES, Gait, GaitScheduler

FR, FL, HR, HL = range(4)
CYCLE = 0.26


def _sample(gait, n=520):
    t = gait.start + np.arange(n) * (4 * gait.cycle / n) + 1e-7
    return t, np.array([gait.contact(ti) for ti in t])


def test_all_gaits_named():
    assert set(GAIT_TABLES) == {"stand", "trot", "bound", "pronk", "pace"}


def test_trot_diagonal_pairs_in_antiphase():
    t, c = _sample(Gait.named("trot", CYCLE))
    np.testing.assert_array_equal(c[:, FR], c[:, HL])
    np.testing.assert_array_equal(c[:, FL], c[:, HR])
    np.testing.assert_array_equal(c[:, FR], 1.0 - c[:, FL])
    assert 0.45 < c[:, FR].mean() < 0.55


def test_pace_lateral_pairs():
    t, c = _sample(Gait.named("pace", CYCLE))
    np.testing.assert_array_equal(c[:, FR], c[:, HR])
    np.testing.assert_array_equal(c[:, FL], c[:, HL])
    np.testing.assert_array_equal(c[:, FR], 1.0 - c[:, FL])


def test_bound_front_and_hind_pairs():
    t, c = _sample(Gait.named("bound", CYCLE))
    np.testing.assert_array_equal(c[:, FR], c[:, FL])
    np.testing.assert_array_equal(c[:, HR], c[:, HL])
    # Front and hind never on the ground together (stance 0.4, offset 0.5).
    assert not np.any((c[:, FR] > 0) & (c[:, HR] > 0))
    assert c[:, FR].any() and c[:, HR].any()


def test_pronk_all_together():
    t, c = _sample(Gait.named("pronk", CYCLE))
    for leg in (FL, HR, HL):
        np.testing.assert_array_equal(c[:, leg], c[:, FR])
    assert c[:, FR].any() and not c[:, FR].all()
    assert c[:, FR].mean() == pytest.approx(0.4, abs=0.01)


def test_stand_always_stance():
    gait = Gait.named("stand", CYCLE)
    t, c = _sample(gait)
    assert np.all(c == 1.0)
    np.testing.assert_array_equal(gait.swing_time, np.zeros(4))
    np.testing.assert_array_equal(gait.time_to_touchdown(0.37), np.zeros(4))


def test_stance_and_swing_times():
    gait = Gait.named("bound", 0.3)
    np.testing.assert_allclose(gait.stance_time, 0.12)
    np.testing.assert_allclose(gait.swing_time, 0.18)


def test_phase_through_stance_and_swing():
    gait = Gait.named("trot", CYCLE)
    # FR: stance on [0, 0.13), swing on [0.13, 0.26) of each cycle.
    for frac in (0.0, 0.1, 0.5, 0.9):
        t = frac * 0.13
        assert gait.contact(t)[FR] == 1.0
        assert gait.phase(t)[FR] == pytest.approx(frac, abs=1e-9)
        assert gait.contact(0.13 + t)[FR] == 0.0
        assert gait.phase(0.13 + t)[FR] == pytest.approx(frac, abs=1e-9)
        # The next cycle repeats.
        assert gait.phase(CYCLE + 0.13 + t)[FR] == pytest.approx(frac,
                                                                 abs=1e-9)
    # FL is half a cycle out: in swing at t = 0.
    assert gait.contact(0.0)[FL] == 0.0
    assert gait.phase(0.0325)[FL] == pytest.approx(0.25, abs=1e-9)
    # Phase rises monotonically inside each stance/swing, in [0, 1).
    t = np.linspace(0.001, 0.129, 50)
    phases = np.array([gait.phase(ti)[FR] for ti in t])
    assert np.all(np.diff(phases) > 0)
    assert phases.min() >= 0.0 and phases.max() < 1.0


def test_contact_table_samples_mid_interval():
    gait = Gait.named("trot", CYCLE)
    dt, horizon = 0.026, 10
    t0 = 0.012
    table = gait.contact_table(t0, horizon, dt)
    assert table.shape == (horizon, 4)
    expected = np.array([gait.contact(t0 + (k + 0.5) * dt)
                         for k in range(horizon)])
    np.testing.assert_array_equal(table, expected)
    # At t0 = 0.012: step 4 covers [0.116, 0.142], middle 0.129 < 0.13, so
    # FR is still in stance; step 5 (middle 0.155) in swing.
    assert table[4, FR] == 1.0 and table[5, FR] == 0.0
    # Sampling at the start of the interval would differ here:
    t_start = 0.13 - 0.005
    table = gait.contact_table(t_start, 1, dt)
    assert table[0, FR] == 0.0 and gait.contact(t_start)[FR] == 1.0


def test_time_to_touchdown():
    gait = Gait.named("trot", CYCLE)
    # FR lifts off at 0.13 and lands at 0.26.
    for t in (0.14, 0.2, 0.25):
        assert gait.time_to_touchdown(t)[FR] == pytest.approx(0.26 - t,
                                                              abs=1e-9)
    assert gait.time_to_touchdown(0.05)[FR] == 0.0
    # FL swings on [0, 0.13).
    assert gait.time_to_touchdown(0.03)[FL] == pytest.approx(0.10, abs=1e-9)


def test_all_feet_stand_before_start():
    gait = Gait.named("trot", CYCLE, start=0.5)
    for t in (0.0, 0.2, 0.499):
        np.testing.assert_array_equal(gait.contact(t), np.ones(4))
        np.testing.assert_array_equal(gait.phase(t), np.zeros(4))
        np.testing.assert_array_equal(gait.time_to_touchdown(t),
                                      np.zeros(4))
    # After the start it runs as a gait started at t = start.
    reference = Gait.named("trot", CYCLE)
    for dt in (0.0, 0.05, 0.2, 0.3):
        np.testing.assert_array_equal(gait.contact(0.5 + dt),
                                      reference.contact(dt))
        np.testing.assert_allclose(gait.phase(0.5 + dt),
                                   reference.phase(dt), atol=1e-9)
    table = gait.contact_table(0.45, 5, 0.026)
    np.testing.assert_array_equal(table[:2], np.ones((2, 4)))  # mid < 0.5
    np.testing.assert_array_equal(table[2], reference.contact(
        0.45 + 2.5 * 0.026 - 0.5))


@pytest.mark.parametrize("t", [0.0, 0.05, 0.14, 0.31, 0.9])
def test_gait_scheduler_output_ports(t):
    gait = Gait.named("trot", CYCLE, start=0.1)
    horizon, dt = 6, 0.026
    system = GaitScheduler(gait, horizon, dt)
    context = system.CreateDefaultContext()
    context.SetTime(t)
    system.ExecuteInitializationEvents(context)    # the held schedule at t
    np.testing.assert_array_equal(
        system.GetOutputPort("contact").Eval(context), gait.contact(t))
    np.testing.assert_allclose(
        system.GetOutputPort("phase").Eval(context), gait.phase(t))
    table = system.GetOutputPort("contact_table").Eval(context)
    assert table.size == 4 * horizon
    np.testing.assert_array_equal(table.reshape(horizon, 4),
                                  gait.contact_table(t, horizon, dt))


def test_gait_scheduler_computes_ahead_for_the_tick():
    """The periodic update runs just before each tick (core/ticks.py)
    and holds the schedule of the tick's time."""
    from drake_ballbot.core.ticks import STAGE_LEAD, STAGES
    gait = Gait.named("trot", CYCLE, start=0.1)
    system = GaitScheduler(gait, 6, 0.026, period=0.002)
    context = system.CreateDefaultContext()
    tick = 0.262
    context.SetTime(tick - STAGES["gait"] * STAGE_LEAD)
    held = system.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_array_equal(held.get_vector(0).value(),
                                  gait.contact(tick))
    np.testing.assert_allclose(held.get_vector(1).value(), gait.phase(tick))
    assert system.evaluations == 1


@pytest.mark.parametrize("name", sorted(GAIT_TABLES))
def test_schedule_and_contact_at_agree_with_contact_and_phase(name):
    """schedule(t) (one evaluation of the legs' phases, what the scheduler
    publishes) is (contact(t) > 0, phase(t)), the phase by hand from the
    module docstring's leg phase; contact_at gives contact(t) at each of
    any times, before the start too; time_to_touchdown is the swing's
    remaining fraction of its duration."""
    gait = Gait.named(name, CYCLE, start=0.1)
    offsets, durations = (np.array(v) for v in GAIT_TABLES[name])
    times = np.random.default_rng(0).uniform(0.0, 1.0, 60)
    for t in times:
        in_stance, phase = gait.schedule(t)
        np.testing.assert_array_equal(in_stance, gait.contact(t) > 0)
        np.testing.assert_array_equal(phase, gait.phase(t))
        leg = ((t - 0.1) / CYCLE - offsets) % 1.0
        by_hand = [0.0 if t < 0.1 else p / d if p < d else (p - d) / (1 - d)
                   for p, d in zip(leg, durations)]
        np.testing.assert_allclose(phase, by_hand, atol=1e-12)
        np.testing.assert_allclose(
            gait.time_to_touchdown(t),
            np.where(in_stance, 0.0, (1 - phase) * gait.swing_time),
            atol=1e-15)
    np.testing.assert_array_equal(
        gait.contact_at(times), np.array([gait.contact(t) for t in times]))


def test_replaced_gait_has_its_own_tables():
    """The arrays a Gait keeps follow its fields through dc.replace."""
    import dataclasses as dc
    trot = Gait.named("trot", CYCLE)
    bound = dc.replace(trot, offsets=GAIT_TABLES["bound"][0],
                       durations=GAIT_TABLES["bound"][1])
    reference = Gait.named("bound", CYCLE)
    for t in np.linspace(0.0, 0.5, 23):
        np.testing.assert_array_equal(bound.contact(t), reference.contact(t))
        np.testing.assert_array_equal(bound.phase(t), reference.phase(t))
    np.testing.assert_array_equal(bound.swing_time, reference.swing_time)
