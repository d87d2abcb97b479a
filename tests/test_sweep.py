"""`ballbot sweep` (drake_ballbot.experiments.sweep): cases run on a Dask
cluster with their overrides, a rerun skips finished cases, a case that
raises or kills its worker becomes an error row while the others finish,
--sample draws reproducible values, bad input exits 2 with one line, and a
sweep runs on a scheduler and a worker started as separate processes.

Cases are ball_passive (the stand controller on the ball) for a second or
less, without replay: cheap runs whose outcome is still a real simulation.
"""

import json
import os
import subprocess
import sys
import time

import cloudpickle
import numpy as np
import pytest

from drake_ballbot import cli
from drake_ballbot.experiments import sweep, sweep_engine
from drake_ballbot.run.metrics import SUMMARY_KEYS

from conftest import BALLBOT, DIAGRAMS, ROOT

# The test runners below are sent to the workers by value (the workers
# cannot import this module).
cloudpickle.register_pickle_by_value(sys.modules[__name__])

PASSIVE = DIAGRAMS / "ball_passive.yaml"
CHEAP = ["output.replay=false", "output.plots=false"]
DASK = ROOT / ".venv" / "bin" / "dask"


@pytest.fixture(scope="module")
def client():
    """One 2-worker LocalCluster for the tests that need no special one."""
    with sweep.open_client(workers=2) as c:
        yield c


def _lines(text):
    return [line for line in text.splitlines() if line.strip()]


def test_grid_runs_every_case_with_its_overrides(tmp_path, client):
    """A 2 x 2 grid gives 4 rows whose runs used their own values: the
    simulated time is the case's `duration`, and the logged ball starts
    at the case's radius."""
    grid = {"ball.radius": [0.8, 1.0], "duration": [0.5, 1.0]}
    result = sweep.run_sweep(PASSIVE, CHEAP, sweep.grid_cases(grid),
                             output=tmp_path, keep_logs=True, client=client,
                             progress=False)
    assert [r["status"] for r in result.rows] == ["ok"] * 4
    rows = sweep.read_results_csv(tmp_path / "results.csv")
    assert [(float(r["ball.radius"]), float(r["duration"])) for r in rows] \
        == [(0.8, 0.5), (0.8, 1.0), (1.0, 0.5), (1.0, 1.0)]
    columns = list(rows[0])
    assert columns[:3] == ["case", "ball.radius", "duration"]
    assert columns[-2:] == ["status", "error"]
    assert set(SUMMARY_KEYS) <= set(columns)
    for row in rows:
        assert float(row["sim_time_s"]) == pytest.approx(
            float(row["duration"]), abs=1e-6)
        folder = tmp_path / "cases" / row["case"]
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["sim_time_s"] == float(row["sim_time_s"])
        log = np.load(folder / "log.npz")
        names = list(log["ball_state__names"])
        z0 = log["ball_state"][0, names.index("ball_z")]
        assert z0 == pytest.approx(float(row["ball.radius"]), abs=0.01)
        # The case's record, as `ballbot run` writes it.
        _assert_case_record(folder, row["case"], {
            "ball.radius": float(row["ball.radius"]),
            "duration": float(row["duration"])})
    definition = json.loads((tmp_path / "sweep.json").read_text())
    assert definition["cases"] == 4 and definition["finished"] == 4
    assert definition["versions"]["drake"] == "1.58.0"
    assert definition["date"] and "git_commit" in definition
    assert (tmp_path / "heatmap_time_up.png").stat().st_size > 1000


def _assert_case_record(folder, case_id, values):
    """scenario.yaml reloads to the case's scenario (its swept values
    among them) and run.json names the case and its `ballbot run`."""
    from drake_ballbot.scenario import load_scenario
    again = load_scenario(folder / "scenario.yaml")
    assert again.name == "ball_passive"
    for key, value in values.items():
        node = again
        for part in key.split("."):
            node = getattr(node, part)
        assert node == value, key
    record = json.loads((folder / "run.json").read_text())
    assert record["sweep"]["case"] == case_id
    assert record["command"][:3] == ["ballbot", "run", str(PASSIVE)]
    assert [o for o in CHEAP if o in record["overrides"]] == CHEAP
    assert record["versions"]["drake"] and record["seeds"] == {"seed": 0}


def _must_not_run(spec):
    raise AssertionError(f"case {spec.case} ran again")


def test_rerun_skips_finished_cases(tmp_path, client):
    cases = sweep.grid_cases({"ball.mass": [1.0, 2.0]})
    first = sweep.run_sweep(PASSIVE, CHEAP, cases, duration=0.3,
                            output=tmp_path, client=client, progress=False)
    stamps = {r["case"]: (tmp_path / "cases" / r["case"] / "summary.json")
              .stat().st_mtime_ns for r in first.rows}
    # Without --keep-logs a case keeps its record all the same.
    for row in first.rows:
        folder = tmp_path / "cases" / row["case"]
        _assert_case_record(folder, row["case"],
                            {"ball.mass": row["ball.mass"]})
        assert not (folder / "log.npz").exists()
    again = sweep.run_sweep(PASSIVE, CHEAP, cases, duration=0.3,
                            output=tmp_path, client=client, progress=False,
                            runner=_must_not_run)
    assert again.skipped == 2 and again.errors == 0
    assert [r["case"] for r in again.rows] == list(stamps)
    assert {r["case"]: (tmp_path / "cases" / r["case"] / "summary.json")
            .stat().st_mtime_ns for r in again.rows} == stamps
    # Another duration is another sweep: nothing is taken for finished.
    other = sweep.prepare_sweep(PASSIVE, CHEAP, cases, duration=0.4,
                                output=tmp_path)
    assert not {c for c, _ in other.cases} & set(stamps)


def _fail_some(spec):
    """Raises for ball.mass 2, kills its worker for ball.mass 3."""
    if "ball.mass=2.0" in spec.overrides:
        raise RuntimeError("deliberate failure\nsecond line")
    if "ball.mass=3.0" in spec.overrides:
        os._exit(3)
    return sweep.run_case(spec)


def test_failing_cases_become_error_rows(tmp_path):
    """A case that raises (after Dask's retry) and one whose worker dies
    become error rows; the others finish, and a rerun tries them again."""
    import dask
    cases = sweep.grid_cases({"ball.mass": [1.0, 2.0, 3.0, 4.0]})
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with sweep.open_client(workers=2) as client:
            result = sweep.run_sweep(PASSIVE, CHEAP, cases, duration=0.3,
                                     output=tmp_path, client=client,
                                     progress=False, runner=_fail_some)
    rows = {r["ball.mass"]: r for r in result.rows}
    assert [rows[m]["status"] for m in (1.0, 2.0, 3.0, 4.0)] == [
        "ok", "error", "error", "ok"]
    assert rows[2.0]["error"] == "RuntimeError: deliberate failure"
    assert rows[3.0]["error"].startswith("KilledWorker")
    csv_rows = sweep.read_results_csv(tmp_path / "results.csv")
    assert [r["status"] for r in csv_rows] == ["ok", "error", "error", "ok"]
    assert csv_rows[1]["sim_time_s"] == ""
    failed = tmp_path / "cases" / rows[2.0]["case"]
    assert "deliberate failure" in (failed / "error.txt").read_text()
    assert not (failed / "summary.json").exists()
    assert json.loads((tmp_path / "sweep.json").read_text())["errors"] == 2
    pending = sweep_engine._SweepState.load(sweep.prepare_sweep(
        PASSIVE, CHEAP, cases, duration=0.3, output=tmp_path)).todo
    assert [values["ball.mass"] for _, values in pending] == [2.0, 3.0]


def _holds_from_threshold(spec):
    """No simulation: a ball stays up from 2 kg at R = 0.5 m and from 1 kg
    at R = 1 m; a 4 kg case must never run (a lower rung always holds)."""
    values = dict(o.split("=", 1) for o in spec.overrides)
    mass, radius = float(values["ball.mass"]), float(values["ball.radius"])
    assert mass < 4.0, "a rung above one that stayed up ran"
    held = mass >= (2.0 if radius == 0.5 else 1.0)
    return {"summary": {"on_ball": held, "fall_time_s": None if held
                        else 0.1}, "files": {}}


def test_ladder_stops_at_the_first_case_that_stays_up(tmp_path, client):
    """--ladder ball.mass: per radius the masses run from the lightest up,
    one at a time, and the heavier ones are not run once one holds; a rerun
    runs nothing and finds the same rows."""
    cases = sweep.grid_cases({"ball.mass": [4.0, 0.5, 1.0, 2.0],
                              "ball.radius": [0.5, 1.0]})
    result = sweep.run_sweep(PASSIVE, CHEAP, cases, duration=0.3,
                             output=tmp_path, client=client, progress=False,
                             runner=_holds_from_threshold,
                             ladder="ball.mass")
    ran = sorted((r["ball.radius"], r["ball.mass"], r["on_ball"])
                 for r in result.rows)
    assert ran == [(0.5, 0.5, False), (0.5, 1.0, False), (0.5, 2.0, True),
                   (1.0, 0.5, False), (1.0, 1.0, True)]
    assert result.not_needed == 3 and result.errors == 0
    assert len(sweep.read_results_csv(tmp_path / "results.csv")) == 5
    again = sweep.run_sweep(PASSIVE, CHEAP, cases, duration=0.3,
                            output=tmp_path, client=client, progress=False,
                            runner=_must_not_run, ladder="ball.mass")
    assert again.skipped == 5 and again.not_needed == 3
    assert [r["case"] for r in again.rows] == [r["case"]
                                               for r in result.rows]


def test_sample_draws_the_same_values_for_the_same_seed(tmp_path):
    ranges = sweep.parse_sample(["initial.robot_offset.0=-0.05:0.05",
                                 "ball.mass=1:4"])
    first = sweep.sample_cases(ranges, 20, seed=3)
    assert sweep.sample_cases(ranges, 20, seed=3) == first
    assert sweep.sample_cases(ranges, 20, seed=4) != first
    offsets = [c["initial.robot_offset.0"] for c in first]
    masses = [c["ball.mass"] for c in first]
    assert -0.05 <= min(offsets) < max(offsets) <= 0.05
    assert 1 <= min(masses) < max(masses) <= 4
    ids = [sweep.prepare_sweep(PASSIVE, CHEAP, first, output=tmp_path).cases
           for _ in range(2)]
    assert ids[0] == ids[1]


def test_wilson_interval():
    low, high = sweep.wilson_interval(5, 10)
    assert (low, high) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert sweep.wilson_interval(0, 10) == pytest.approx([0.0, 0.2775],
                                                         abs=1e-4)
    assert sweep.wilson_interval(10, 10) == pytest.approx([0.7225, 1.0],
                                                          abs=1e-4)
    assert sweep.wilson_interval(0, 0) is None
    rows = [{"status": "ok", "on_ball": True}, {"status": "ok",
                                                "on_ball": False},
            {"status": "error"}, {"status": "ok", "on_ball": None,
                                  "fell": False}]
    figures = sweep.success_figures(rows)
    assert figures["success_runs"] == 3 and figures["successes"] == 2
    assert figures["success_rate"] == pytest.approx(2 / 3)


def test_grid_values_are_yaml_scalars():
    grid = sweep.parse_grid(["controller.kind=proposed,baseline",
                             "ball.mass=0.5, 1e-1 ,2", "ball.shell=true"])
    assert grid == {"controller.kind": ["proposed", "baseline"],
                    "ball.mass": [0.5, 0.1, 2], "ball.shell": [True]}
    assert sweep.override_text("controller.kind", "on") == (
        'controller.kind="on"')


P = str(PASSIVE)
# (arguments after `sweep`, fragments the one stderr line must contain)
BAD_SWEEPS = [
    ([P, "--grid", "ball.mass"], ["--grid", "KEY=V1,V2"]),
    ([P, "--grid", "ball.mass=1,,2"], ["--grid", "empty value"]),
    ([P, "--grid", "ball.mass=[1,2]"], ["--grid", "scalar"]),
    ([P, "--grid", "ball.mass=1", "--grid", "ball.mass=2"], ["given twice"]),
    ([P, "--sample", "ball.mass=1-4", "--runs", "2"], ["--sample",
                                                       "LOW:HIGH"]),
    ([P, "--sample", "ball.mass=1:x", "--runs", "2"], ["--sample",
                                                       "LOW:HIGH"]),
    ([P, "--sample", "ball.mass=4:1", "--runs", "2"], ["LOW", "below"]),
    ([P, "--sample", "ball.mass=1:4"], ["--sample", "--runs"]),
    ([P, "--grid", "ball.mas=1,2"], ["'ball.mas'", "allowed", "mass"]),
    ([P, "--grid", "ball.mass=a,b"], ["ball.mass", "a number"]),
    ([P, "--grid", "ball.mass=1,-1"], ["ball.mass", "> 0"]),
    ([P, "--sample", "controller.mpc.horizon=1:3", "--runs", "2"],
     ["controller.mpc.horizon", "an integer"]),
    ([P, "--grid", "initial.robot_offset=0.1"], ["initial.robot_offset",
                                                  "a list"]),
    ([P, "--grid", "initial.robot_offset.2=0.1"], ["initial.robot_offset",
                                                    "2 elements"]),
    ([P], ["--grid", "--sample"]),
    ([P, "--grid", "ball.mass=1", "--sample", "ball.radius=1:2", "--runs",
      "2"], ["--grid", "--sample", "exclude"]),
    ([P, "--grid", "ball.mass=1", "--runs", "3"], ["--runs", "--sample"]),
    ([P, "--grid", "ball.mass=1", "--seed", "3"], ["--seed", "--sample"]),
    ([P, "--grid", "ball.mass=1", "--set", "ball.mass=2"], ["ball.mass",
                                                            "both"]),
    ([P, "--grid", "ball.mass=1", "--workers", "0"], ["--workers"]),
    ([P, "--grid", "ball.mass=1", "--workers", "x"], ["--workers"]),
    ([P, "--grid", "ball.mass=1", "--duration", "0"], ["--duration", "> 0"]),
    ([P, "--grid", "ball.mass=1", "--runs", "x"], ["--runs"]),
    ([P, "--grid", "ball.mass=1", "--ladder", "ball.radius"],
     ["--ladder", "ball.radius", "--grid key"]),
    ([P, "--grid", "controller.kind=proposed,baseline", "--ladder",
      "controller.kind"], ["--ladder", "numbers"]),
    ([P, "--sample", "ball.mass=1:4", "--runs", "2", "--ladder",
      "ball.mass"], ["--ladder", "--sample"]),
    ([str(DIAGRAMS / "nope.yaml"), "--grid", "ball.mass=1"],
     ["nope.yaml", "no such scenario file"]),
    ([P, "--grid", "ball.mass=1", "--scheduler", "nonsense"],
     ["--scheduler", "nonsense", "cannot connect"]),
    ([P, "--grid", "ball.mass=1", "--scheduler", "tcp://127.0.0.1:9"],
     ["--scheduler", "tcp://127.0.0.1:9", "cannot connect"]),
]


@pytest.mark.parametrize("args, fragments", BAD_SWEEPS,
                         ids=[" ".join(a[1:]) for a, _ in BAD_SWEEPS])
def test_bad_sweep_input_exits_2_with_one_line(args, fragments, capsys,
                                               tmp_path):
    out = tmp_path / "out"
    assert cli.main(["sweep", *args, "--output", str(out)]) == 2
    captured = capsys.readouterr()
    lines = _lines(captured.err)
    assert len(lines) == 1, captured.err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert "Traceback" not in captured.err
    assert not out.exists()  # refused before anything ran or was written


def _start(*args, cwd):
    return subprocess.Popen([str(DASK), *args], cwd=cwd,
                            stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def _wait_for(path, process, timeout=60):
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert process.poll() is None, "the dask scheduler exited"
        assert time.monotonic() < deadline, "no scheduler file"
        time.sleep(0.1)
    return json.loads(path.read_text())["address"]


def _stop(process):
    process.terminate()
    try:
        process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def test_sample_sweep_on_a_separate_scheduler_and_worker(tmp_path):
    """`dask scheduler` and `dask worker` as their own processes, and
    `ballbot sweep --scheduler` as a third, as on a cluster."""
    file = tmp_path / "scheduler.json"
    scheduler = _start("scheduler", "--host", "127.0.0.1", "--port", "0",
                       "--no-dashboard", "--dashboard-address",
                       "127.0.0.1:0", "--scheduler-file", str(file),
                       cwd=tmp_path)
    worker = None
    try:
        address = _wait_for(file, scheduler)
        assert address.startswith("tcp://127.0.0.1:")
        worker = _start("worker", address, "--nworkers", "1", "--nthreads",
                        "1", "--no-dashboard", "--local-directory",
                        str(tmp_path / "worker"), cwd=tmp_path)
        out = tmp_path / "out"
        run = subprocess.run(
            [str(BALLBOT), "sweep", str(PASSIVE), "--set", CHEAP[0],
             "--sample", "initial.robot_offset.0=-0.02:0.02", "--runs", "2",
             "--seed", "5", "--duration", "0.3", "--scheduler", address,
             "--output", str(out), "--quiet"],
            capture_output=True, text=True, cwd=ROOT, timeout=300)
    finally:
        for process in (worker, scheduler):
            if process is not None:
                _stop(process)
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr
    rows = sweep.read_results_csv(out / "results.csv")
    drawn = sweep.sample_cases({"initial.robot_offset.0": (-0.02, 0.02)}, 2,
                               seed=5)
    assert [float(r["initial.robot_offset.0"]) for r in rows] == [
        c["initial.robot_offset.0"] for c in drawn]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    definition = json.loads((out / "sweep.json").read_text())
    assert definition["mode"] == "sample" and definition["seed"] == 5
    successes = sum(r["on_ball"] == "true" for r in rows)
    assert definition["success_rate"] == successes / 2
    assert definition["success_interval"] == pytest.approx(
        sweep.wilson_interval(successes, 2))


def test_plots_leave_out_keys_that_are_lists(tmp_path):
    """A case list sweeping a whole list (a push's `disturbances`) beside a
    number: the number gets its plot, the list is no axis, nothing
    raises."""
    from drake_ballbot.experiments.sweep_plots import write_sweep_plots
    push = [{"time": 3.0, "impulse": [2.0, 0.0, 0.0]}]
    rows = [{"status": "ok", "ball.mass": m, "disturbances": push,
             "on_ball": m > 1, "fall_time_s": None if m > 1 else 1.0,
             "sim_time_s": 2.0, "ball_position_rmse_m": 0.01 * m}
            for m in (1.0, 2.0)]
    paths = write_sweep_plots(tmp_path, ["ball.mass", "disturbances"], rows,
                              mode="cases", duration=2.0)
    assert [p.name for p in paths] == ["metric_vs_ball.mass.png"]
    assert paths[0].stat().st_size > 1000
    assert write_sweep_plots(tmp_path, ["disturbances"], rows) == []
