"""A run's plots (drake_ballbot.run.plots): every figure has a title, every
axis a unit, yaw is unwrapped, and a long run's force figures show its
last seconds beside the whole run."""

import dataclasses as dc

import numpy as np
import pytest

from drake_ballbot.run import plots
from drake_ballbot.scenario import load_scenario

from conftest import DIAGRAMS


@pytest.fixture(scope="module")
def ball_run():
    from drake_ballbot.run.simulation import simulate
    scenario = load_scenario(DIAGRAMS / "ball_circle.yaml",
                             ["output.replay=false"])
    return simulate(scenario, duration=0.6)


def _figures(result, tmp_path, monkeypatch):
    """{file name: figure} that write_plots makes (not saved)."""
    import matplotlib.pyplot as plt
    plt.close("all")
    made = {}

    def keep(fig, path):
        made[path.name] = fig
        return path
    monkeypatch.setattr(plots, "_save", keep)
    plots.write_plots(result, tmp_path)
    return made


def test_every_figure_has_a_title_and_every_axis_a_unit(ball_run, tmp_path,
                                                        monkeypatch):
    figures = _figures(ball_run, tmp_path, monkeypatch)
    assert {"trunk_and_ball.png", "attitude.png", "velocity.png",
            "forces_z.png", "forces_x.png", "ball_path.png",
            "ball_speed.png", "ball_torque.png"} <= set(figures)
    for name, fig in figures.items():
        titles = [fig._suptitle.get_text() if fig._suptitle else ""] + [
            ax.get_title() for ax in fig.axes]
        assert any(titles), name
        for ax in fig.axes:
            assert "(" in ax.get_ylabel() and ax.get_ylabel().endswith(")"), (
                name, ax.get_ylabel())
        # The x unit once per column: on the bottom axes of each.
        bottoms = [ax for ax in fig.axes
                   if ax.get_subplotspec().is_last_row()]
        for ax in bottoms:
            assert ax.get_xlabel().endswith(")"), (name, ax.get_xlabel())
    import matplotlib.pyplot as plt
    plt.close("all")


def test_yaw_is_unwrapped_and_the_reference_follows_it():
    t = np.linspace(0, 10, 500)
    true_yaw = 0.8 * t                      # four turns and more
    wrapped = np.angle(np.exp(1j * true_yaw))
    reference = np.angle(np.exp(1j * (true_yaw + 0.05)))
    actual, ref = plots.unwrapped_yaw(wrapped, reference)
    np.testing.assert_allclose(actual, true_yaw, atol=1e-9)
    np.testing.assert_allclose(ref, true_yaw + 0.05, atol=1e-9)
    assert np.max(np.abs(np.diff(actual))) < 0.1


def test_a_long_run_shows_its_last_seconds_beside_it(ball_run, tmp_path,
                                                     monkeypatch):
    # The short run's samples stretched over 10 s (the figure's layout
    # depends on the time span only).
    log = dict(ball_run.log)
    log["time"] = np.linspace(0.0, 10.0, log["time"].size)
    long_run = dc.replace(ball_run, log=log)
    figures = _figures(long_run, tmp_path, monkeypatch)
    fig = figures["forces_z.png"]
    assert len(fig.axes) == 8
    right = [ax for ax in fig.axes if ax.get_subplotspec().colspan.start]
    assert right[0].get_title() == f"last {plots.FORCE_WINDOW:g} s"
    low, high = right[-1].get_xlim()
    assert high - low < 1.5 * plots.FORCE_WINDOW
    short = _figures(ball_run, tmp_path, monkeypatch)["forces_z.png"]
    assert len(short.axes) == 4
    import matplotlib.pyplot as plt
    plt.close("all")
