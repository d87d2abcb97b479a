"""Cases of one scenario, run in parallel on Dask's distributed scheduler.

    ballbot sweep SCENARIO [--set K=V ...]
                  (--grid KEY=V1,V2,... ... | --sample KEY=LOW:HIGH ...
                   --runs N [--seed S])
                  [--duration S] [--workers N] [--scheduler tcp://HOST:PORT]
                  [--ladder KEY] [--output DIR] [--keep-logs] [--quiet]

With `--ladder KEY` (a --grid key) the cases that differ only in KEY form a
ladder climbed from KEY's smallest value: a rung runs only after the rungs
below it ran and fell, and the rest of a ladder is not run once a rung
stays up ("the lightest ball held" costs a few runs, not the whole grid).

From Python:

    from drake_ballbot.experiments.sweep import grid_cases, run_sweep
    result = run_sweep("diagrams/ball_hold.yaml", ["controller.kind=baseline"],
                       grid_cases({"ball.mass": [0.5, 1.0, 2.0]}),
                       duration=15.0, output="runs/mass")
    result.rows          # one dict per case: the columns of results.csv

A case is sent to a worker as plain data (the scenario's path and its
override strings): the worker loads, builds and simulates it there, because
pydrake Systems, Contexts and Simulators do not pickle.  It sends back the
summary and, with keep_logs, the bytes of the files `ballbot run` writes, so
that a cluster needs no shared file system for the outputs (its workers do
need this package and the scenario files at the same paths).  The parent
writes DIR/cases/<id>/ as each case finishes, summary.json last: a case
whose summary.json exists is finished, and a rerun into the same DIR skips
it.  results.csv is rewritten after every finished case, so an interrupted
sweep loses no finished case.
"""

import contextlib
import csv
import dataclasses as dc
import datetime
import hashlib
import importlib.metadata
import io
import itertools
import json
import logging
import math
import os
from pathlib import Path
import platform
import subprocess
import sys
import tempfile
import time
import traceback

import numpy as np
import yaml

from drake_ballbot.scenario import load_scenario, parse_yaml as _parse_yaml

PACKAGE_ROOT = Path(__file__).resolve().parent.parent.parent
CONNECT_TIMEOUT_S = 5     # an unreachable --scheduler is reported this fast
WORKER_WAIT_S = 30        # for a first worker to join a --scheduler
RETRIES = 1               # Dask's retries of a case that raised
WILSON_Z = 1.959964       # 95 % two-sided


class SweepError(ValueError):
    """Bad sweep input; the message is one line meant for the user (the
    `ballbot` command prints it and exits with status 2)."""


@dc.dataclass(frozen=True)
class CaseSpec:
    """One case as plain data: everything a worker needs to run it."""
    case: str
    scenario: str
    overrides: tuple
    duration: float | None
    keep_logs: bool


@dc.dataclass
class Sweep:
    """A validated sweep: its cases and where their results go.

    `cases` holds (case id, {dotted key: value}) pairs; `keys` the swept
    keys in column order; `definition` what sweep.json records of how the
    cases were made (grid, sample ranges and seed, or a list)."""
    scenario: Path
    base: list
    keys: list
    cases: list
    duration: float | None
    output: Path
    keep_logs: bool
    definition: dict
    case_duration: float = 0.0   # simulated seconds of a case, for ordering
    ladder: str | None = None    # a swept key climbed per ladder (see top)

    def rung(self, values):
        """(the ladder a case is on, its height), or None without one."""
        if self.ladder is None:
            return None
        group = tuple((k, json.dumps(values.get(k))) for k in self.keys
                      if k != self.ladder)
        return group, values[self.ladder]

    def spec(self, case_id, values):
        overrides = [*self.base, *(override_text(k, v)
                                   for k, v in values.items())]
        return CaseSpec(case=case_id, scenario=str(self.scenario.resolve()),
                        overrides=tuple(overrides), duration=self.duration,
                        keep_logs=self.keep_logs)


@dc.dataclass
class SweepResult:
    """What a sweep produced: the rows of results.csv and where it is."""
    sweep: Sweep
    rows: list
    skipped: int           # finished before this run (resumed)
    wall_time: float
    not_needed: int = 0    # ladder rungs above one that stayed up

    @property
    def errors(self):
        return sum(row["status"] == "error" for row in self.rows)

    @property
    def output(self):
        return self.sweep.output


# --------------------------------------------------------------------------
# Cases.


def parse_grid(texts):
    """`--grid KEY=V1,V2,...` options -> {key: [values]} (YAML scalars)."""
    grid = {}
    for text in texts:
        key, values = _split_option("--grid", text, "KEY=V1,V2,...",
                                    "ball.mass=0.5,1,2")
        tokens = [t.strip() for t in values.split(",")]
        if not all(tokens):
            raise SweepError(f"ballbot: --grid {text!r}: an empty value "
                             "(expected KEY=V1,V2,...)")
        parsed = [_scalar("--grid", key, token) for token in tokens]
        _new_key("--grid", key, grid)
        grid[key] = parsed
    return grid


def parse_sample(texts):
    """`--sample KEY=LOW:HIGH` options -> {key: (low, high)}."""
    ranges = {}
    for text in texts:
        key, bounds = _split_option("--sample", text, "KEY=LOW:HIGH",
                                    "ball.mass=1:4")
        low, sep, high = bounds.partition(":")
        try:
            low, high = float(low), float(high)
        except ValueError:
            low = high = math.nan
        if not sep or not (math.isfinite(low) and math.isfinite(high)):
            raise SweepError(f"ballbot: --sample {text!r}: expected "
                             "KEY=LOW:HIGH with two finite numbers, e.g. "
                             "ball.mass=1:4")
        if not low < high:
            raise SweepError(f"ballbot: --sample {text!r}: LOW must be "
                             "below HIGH")
        _new_key("--sample", key, ranges)
        ranges[key] = (low, high)
    return ranges


def _split_option(option, text, form, example):
    key, sep, rest = text.partition("=")
    key = key.strip()
    if not sep or not key or not rest.strip():
        raise SweepError(f"ballbot: {option} {text!r}: expected {form}, "
                         f"e.g. {example}")
    return key, rest


def _scalar(option, key, token):
    try:
        value = _parse_yaml(token)
    except yaml.YAMLError:
        value = None
    if value is None or isinstance(value, (list, dict)):
        raise SweepError(f"ballbot: {option} {key}: {token!r} is not a "
                         "scalar value (a number, true/false or a word)")
    return value


def _new_key(option, key, seen):
    if key in seen:
        raise SweepError(f"ballbot: {option} {key}: given twice")


def grid_cases(grid):
    """Every combination of the grid's values, the first key varying
    slowest: {a: [1, 2], b: [x, y]} -> a1 bx, a1 by, a2 bx, a2 by."""
    keys = list(grid)
    return [dict(zip(keys, combo))
            for combo in itertools.product(*(grid[k] for k in keys))]


def sample_cases(ranges, runs, seed=0):
    """`runs` cases of values drawn uniformly in [low, high], the same for
    the same seed (numpy's default generator, one row a run)."""
    rng = np.random.default_rng(seed)
    keys = list(ranges)
    lows = np.array([ranges[k][0] for k in keys])
    highs = np.array([ranges[k][1] for k in keys])
    draws = rng.uniform(lows, highs, size=(runs, len(keys)))
    return [{k: float(v) for k, v in zip(keys, row)} for row in draws]


def override_text(key, value):
    """`key=value` as `--set` takes it; JSON is YAML, and quoting a string
    keeps words such as `on` or `null` strings."""
    return f"{key}={json.dumps(value)}"


def case_ids(scenario, base, cases, duration):
    """Stable ids `<index>-<hash>`: the hash covers the scenario file's
    text, all overrides and the duration, so that a rerun of the same sweep
    finds its finished cases and a changed sweep never mistakes another's
    results for its own."""
    text = Path(scenario).read_text()
    width = max(3, len(str(len(cases) - 1)))
    ids = []
    for index, values in enumerate(cases):
        overrides = [*base, *(override_text(k, v) for k, v in values.items())]
        blob = json.dumps({"scenario": text, "overrides": overrides,
                           "duration": duration}, sort_keys=True)
        digest = hashlib.sha256(blob.encode()).hexdigest()[:8]
        ids.append(f"{index:0{width}d}-{digest}")
    return ids


def prepare_sweep(scenario, base=(), cases=(), *, duration=None,
                  output=None, keep_logs=False, definition=None,
                  ladder=None):
    """Checks every case's scenario in this process (load_scenario raises a
    one-line ScenarioError naming the key) and returns a Sweep; nothing has
    run yet.  `ladder`: a swept key with numbers, climbed per ladder (see
    the module's docstring)."""
    from drake_ballbot.cli import resolve_scenario_path
    scenario = resolve_scenario_path(str(scenario))
    base = list(base)
    cases = [dict(c) for c in cases]
    if not cases:
        raise SweepError("ballbot: the sweep has no cases")
    if duration is not None and not 0 < duration < math.inf:
        raise SweepError(f"ballbot: --duration {duration}: must be a finite "
                         "number > 0")
    keys = list(dict.fromkeys(k for c in cases for k in c))
    base_keys = {o.partition("=")[0].strip() for o in base}
    for key in keys:
        if key in base_keys:
            raise SweepError(f"ballbot: {key} is both set (--set) and swept")
    if ladder is not None and (ladder not in keys or not all(
            isinstance(c.get(ladder), (int, float))
            and not isinstance(c.get(ladder), bool) for c in cases)):
        raise SweepError(f"ballbot: --ladder {ladder}: must be a --grid key "
                         f"with numbers (swept: {', '.join(keys)})")
    loaded = None
    for values in cases:
        loaded = load_scenario(scenario, [*base, *(
            override_text(k, v) for k, v in values.items())])
    output = Path(output) if output is not None else (
        Path("runs") / f"sweep_{loaded.name}")
    check_output(output)
    ids = case_ids(scenario, base, cases, duration)
    return Sweep(scenario=scenario, base=base, keys=keys,
                 cases=list(zip(ids, cases)), duration=duration,
                 output=output, keep_logs=keep_logs,
                 definition=definition or {"mode": "cases"},
                 case_duration=duration or loaded.duration, ladder=ladder)


def check_output(folder):
    """Refuses an output folder that cannot be made, before anything runs
    (and without making it: a sweep refused later leaves nothing behind)."""
    folder = Path(folder).absolute()
    existing = next(p for p in (folder, *folder.parents) if p.exists())
    if not existing.is_dir():
        raise SweepError(f"ballbot: --output {folder}: {existing} is not a "
                         "folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise SweepError(f"ballbot: --output {folder}: {existing} is not "
                         "writable")


# --------------------------------------------------------------------------
# Running.


def default_workers():
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


@contextlib.contextmanager
def open_client(*, workers=None, scheduler=None):
    """A Dask client: to the cluster at `scheduler`, else to a new
    LocalCluster of `workers` processes with one thread each (one
    simulation is single-threaded Python-driven work; two in one process
    would contend for the GIL)."""
    from dask.distributed import Client, LocalCluster
    if scheduler:
        client = _connect(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    workers = workers or default_workers()
    # Without a dashboard the scheduler still serves a few HTTP routes, by
    # default on port 8787 (warning when another cluster has it): an
    # ephemeral port on the loopback instead.
    with LocalCluster(n_workers=workers, threads_per_worker=1,
                      processes=True, dashboard_address=None,
                      scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                      silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        yield client


def _connect(address):
    from dask.distributed import Client
    try:
        client = Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
    except Exception as e:  # noqa: BLE001  OSError, TimeoutError, ValueError
        raise SweepError(f"ballbot: --scheduler {address}: cannot connect "
                         f"({_one_line(e)})") from None
    try:
        client.wait_for_workers(1, timeout=WORKER_WAIT_S)
    except Exception:  # noqa: BLE001  (TimeoutError)
        client.close()
        raise SweepError(f"ballbot: --scheduler {address}: no worker joined "
                         f"within {WORKER_WAIT_S} s (start one with `dask "
                         f"worker {address}`)") from None
    return client


def run_case(spec):
    """Runs one case (in a worker).  Returns {"summary": dict, "files":
    {name: bytes}}: with keep_logs the log, replay and plots that `ballbot
    run` writes, written by the same writer into a scratch folder."""
    from drake_ballbot.cli import quiet_drake_logs
    from drake_ballbot.outputs import write_outputs
    from drake_ballbot.simulation import make_meshcat, simulate

    quiet_drake_logs()
    scenario = load_scenario(spec.scenario, list(spec.overrides))
    if not spec.keep_logs:
        scenario.output.replay = False
        scenario.output.plots = False
        result = simulate(scenario, duration=spec.duration)
        return {"summary": result.summary, "files": {}}
    meshcat = make_meshcat() if scenario.output.replay else None
    result = simulate(scenario, duration=spec.duration, meshcat=meshcat)
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        write_outputs(result, scratch, meshcat)
        files = {p.name: p.read_bytes() for p in sorted(scratch.iterdir())
                 if p.name != "summary.json"}
    return {"summary": result.summary, "files": files}


def run_sweep(scenario, base_overrides=(), cases=(), *, duration=None,
              workers=None, scheduler=None, output=None, keep_logs=False,
              progress=True, definition=None, client=None, runner=None,
              ladder=None):
    """Prepares (validates) and runs one sweep; returns its SweepResult.

    Args:
        scenario: a scenario file, or the name of one in diagrams/.
        base_overrides: `KEY=VALUE` strings applied to every case.
        cases: a list of {dotted key: value} dicts, one per case (see
            grid_cases, sample_cases).
        duration: simulated seconds of every case (default: the
            scenario's).
        workers, scheduler: a LocalCluster of `workers` processes (default:
            the cores), or the cluster at `scheduler` (tcp://HOST:PORT).
        output: the sweep's folder (default runs/sweep_<scenario name>).
        keep_logs: also keep each case's log.npz, replay.html and plots.
        progress: show a progress bar on stderr.
        client: an existing Dask client to use instead.
        runner: the function run per case (default run_case); it receives
            a CaseSpec and must be importable, or picklable, in the workers.
        ladder: a swept key climbed per ladder (module docstring).
    """
    sweep = prepare_sweep(scenario, base_overrides, cases, duration=duration,
                          output=output, keep_logs=keep_logs,
                          definition=definition, ladder=ladder)
    (result,) = run_sweeps([sweep], workers=workers, scheduler=scheduler,
                           progress=progress, client=client, runner=runner)
    return result


def run_sweeps(sweeps, *, workers=None, scheduler=None, progress=True,
               client=None, runner=None):
    """Runs the cases of several prepared sweeps together on one cluster
    (the report's experiments keep every worker busy to the end), each into
    its own folder.  No cluster is started when every case is finished."""
    start = time.perf_counter()
    states = [_SweepState.load(sweep) for sweep in sweeps]
    todo = [(state, case_id, values) for state in states
            for case_id, values in state.todo]
    if not todo:
        for state in states:
            state.begin()
    elif client is not None:
        _run_cases(client, todo, states, progress, runner or run_case)
    else:
        count = min(workers or default_workers(), len(todo))
        with open_client(workers=count, scheduler=scheduler) as client:
            _run_cases(client, todo, states, progress, runner or run_case)
    wall = time.perf_counter() - start
    return [state.finish(wall) for state in states]


def _run_cases(client, todo, states, progress, runner):
    """Runs the cases with as many in flight as the cluster has threads,
    longest first (the last to finish are then short ones), submitting the
    next as one finishes.  Dask would otherwise hand every case to a worker
    at once, and a worker that dies would take its queued cases with it."""
    from dask.distributed import as_completed
    for state in states:  # connected: now the folders are made
        state.begin()
    done = sum(len(s.rows) for s in states)
    bar = _CaseBar(done + len(todo), done) if progress else None
    pending = sorted(todo, key=lambda item: (-item[0].sweep.case_duration,
                                             item[0].height(item[2])))
    futures = {}
    running = as_completed()

    def fill():
        slots = max(1, sum(client.nthreads().values()))
        for item in list(pending):
            if len(futures) >= slots:
                break
            state, case_id, values = item
            if state.settled(values):      # a lower rung stayed up
                pending.remove(item)
                state.drop(case_id)
                if bar is not None:
                    bar.not_needed()
                continue
            if state.waiting(case_id, values):   # a lower rung still runs
                continue
            pending.remove(item)
            future = client.submit(runner, state.sweep.spec(case_id, values),
                                   retries=RETRIES, pure=False)
            futures[future] = item
            running.add(future)

    try:
        fill()
        for future in running:
            state, case_id, values = futures.pop(future)
            try:
                row = state.store(case_id, values, future.result())
            except Exception as error:  # noqa: BLE001  raised or worker died
                row = state.store_error(case_id, values, error)
            future.release()
            if bar is not None:
                bar.update(row["status"] == "error")
            fill()
    finally:
        if bar is not None:
            bar.close()
        for future in futures:
            future.cancel()


class _CaseBar:
    """tqdm bar over cases: done / total, failures, time left."""

    def __init__(self, total, done):
        from tqdm import tqdm
        self._total = total
        self._failures = 0
        self._bar = tqdm(total=total, initial=done, unit="case",
                         desc="sweep", file=sys.stderr, bar_format=(
                             "{desc}: {percentage:3.0f}%|{bar}| {n}/{total} "
                             "cases{postfix} [{elapsed}<{remaining}]"))

    def update(self, failed):
        self._failures += bool(failed)
        if self._failures:
            self._bar.set_postfix_str(f"{self._failures} failed",
                                      refresh=False)
        self._bar.update(1)

    def not_needed(self):
        """A ladder's rung above one that stayed up: off the total."""
        self._total -= 1
        self._bar.total = self._total
        self._bar.refresh()

    def close(self):
        self._bar.close()


@dc.dataclass
class _SweepState:
    """One sweep's rows while it runs, and its files."""
    sweep: Sweep
    rows: dict
    todo: list
    unfinished: dict = dc.field(default_factory=dict)
    not_needed: int = 0
    resumed: int = 0

    @classmethod
    def load(cls, sweep):
        """The finished cases (from their summary.json) and the rest, less
        the ladder rungs above one that stayed up."""
        state = cls(sweep=sweep, rows={}, todo=[])
        for case_id, values in sweep.cases:
            summary = read_summary(sweep.output / "cases" / case_id)
            if summary is None:
                state.todo.append((case_id, values))
            else:
                state.rows[case_id] = _row(case_id, values, summary)
        todo = [(i, v) for i, v in state.todo if not state.settled(v)]
        state.not_needed = len(state.todo) - len(todo)
        state.resumed = len(state.rows)
        state.todo = todo
        state.unfinished = dict(todo)
        return state

    def height(self, values):
        rung = self.sweep.rung(values)
        return 0 if rung is None else rung[1]

    def _below(self, values, case_ids):
        """The ids among `case_ids` on the same ladder, lower down."""
        rung = self.sweep.rung(values)
        if rung is None:
            return []
        values_of = dict(self.sweep.cases)
        out = []
        for case_id in case_ids:
            group, height = self.sweep.rung(values_of[case_id])
            if group == rung[0] and height < rung[1]:
                out.append(case_id)
        return out

    def settled(self, values):
        """Whether a lower rung of this case's ladder stayed up."""
        return any(succeeded(self.rows[case_id])
                   for case_id in self._below(values, self.rows))

    def waiting(self, case_id, values):
        """Whether a lower rung of this case's ladder has not finished."""
        return bool(self._below(values, self.unfinished))

    def drop(self, case_id):
        self.unfinished.pop(case_id, None)
        self.not_needed += 1

    def begin(self):
        """Makes the folder and writes sweep.json and results.csv as they
        stand before any case runs."""
        try:
            (self.sweep.output / "cases").mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SweepError(f"ballbot: --output {self.sweep.output}: "
                             f"{e.strerror}") from None
        write_sweep_json(self.sweep, None, self.rows.values())
        self.write_csv()

    def store(self, case_id, values, output):
        folder = self.sweep.output / "cases" / case_id
        folder.mkdir(parents=True, exist_ok=True)
        for name, data in output["files"].items():
            (folder / name).write_bytes(data)
        (folder / "error.txt").unlink(missing_ok=True)
        _write_atomic(folder / "summary.json",
                      json.dumps(output["summary"], indent=2) + "\n")
        return self._add(_row(case_id, values, output["summary"]))

    def store_error(self, case_id, values, error):
        folder = self.sweep.output / "cases" / case_id
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "error.txt").write_text("".join(
            traceback.format_exception(error)))
        return self._add(_row(case_id, values, {}, error=_one_line(error)))

    def _add(self, row):
        self.unfinished.pop(row["case"], None)
        self.rows[row["case"]] = row
        self.write_csv()
        return row

    def ordered_rows(self):
        return [self.rows[case_id] for case_id, _ in self.sweep.cases
                if case_id in self.rows]

    def write_csv(self):
        write_results_csv(self.sweep.output / "results.csv", self.sweep.keys,
                          self.ordered_rows())

    def finish(self, wall):
        rows = self.ordered_rows()
        write_sweep_json(self.sweep, wall, rows)
        from drake_ballbot.experiments.sweep_plots import write_sweep_plots
        write_sweep_plots(self.sweep.output, self.sweep.keys, rows,
                          self.sweep.definition.get("mode", "grid"),
                          duration=self.sweep.case_duration)
        return SweepResult(sweep=self.sweep, rows=rows, skipped=self.resumed,
                           wall_time=wall, not_needed=self.not_needed)


def _row(case_id, values, summary, error=""):
    return {"case": case_id, **values, **summary,
            "status": "error" if error else "ok", "error": error}


def _one_line(error):
    text = str(error).strip().splitlines()
    name = type(error).__name__
    return f"{name}: {text[0]}" if text else name


def _write_atomic(path, text):
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    partial.replace(path)


def read_summary(folder):
    """A finished case's summary, or None (no summary.json, or a damaged
    one, which is then run again)."""
    try:
        return json.loads((Path(folder) / "summary.json").read_text())
    except (OSError, ValueError):
        return None


# --------------------------------------------------------------------------
# results.csv and sweep.json.


def results_columns(keys, rows):
    """case, the swept keys, every summary key (metrics.SUMMARY_KEYS first,
    then any other a summary has), status, error."""
    from drake_ballbot.metrics import SUMMARY_KEYS
    fixed = {"case", "status", "error", *keys}
    summary_keys = list(SUMMARY_KEYS)
    for row in rows:
        summary_keys += [k for k in row if k not in fixed
                         and k not in summary_keys]
    return ["case", *keys, *summary_keys, "status", "error"]


def _csv_value(value):
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return value


def write_results_csv(path, keys, rows):
    """Writes results.csv whole (through a temporary file, so that a reader
    or an interruption never sees half a file)."""
    columns = results_columns(keys, rows)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({c: _csv_value(row.get(c)) for c in columns})
    _write_atomic(Path(path), text.getvalue())


def read_results_csv(path):
    """results.csv back as a list of dicts of strings."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def succeeded(row):
    """A run that stayed up: on the ball (summary `on_ball`), on flat ground
    not fallen.  None for a case that ended in an error."""
    if row.get("status") != "ok":
        return None
    if row.get("on_ball") is not None:
        return bool(row["on_ball"])
    return not row.get("fell", False)


def wilson_interval(successes, n, z=WILSON_Z):
    """The Wilson score interval [low, high] of a binomial proportion (95 %
    by default); good also near 0 and 1 and for small n, unlike p +- z se."""
    if n == 0:
        return None
    p = successes / n
    denominator = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denominator
    return [max(0.0, centre - half), min(1.0, centre + half)]


def success_figures(rows):
    """success_rate and its Wilson interval over the cases that ran (error
    rows are not runs and are left out)."""
    outcomes = [s for s in map(succeeded, rows) if s is not None]
    n, k = len(outcomes), sum(outcomes)
    return {"success_runs": n, "successes": k,
            "success_rate": k / n if n else None,
            "success_interval": wilson_interval(k, n)}


def versions():
    """Versions of what produced the results."""
    out = {"python": platform.python_version()}
    for name in ("drake-ballbot", "drake", "dask", "distributed", "numpy"):
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def git_commit():
    """(commit, dirty) of the checkout the package runs from, or (None,
    None) outside a git checkout."""
    def git(*args):
        return subprocess.run(["git", "-C", str(PACKAGE_ROOT), *args],
                              capture_output=True, text=True, timeout=10)
    try:
        head = git("rev-parse", "HEAD")
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None, None
    if head.returncode != 0:
        return None, None
    return head.stdout.strip(), bool(status.stdout.strip())


def provenance():
    """Versions, git commit and date, as sweep.json and the report record
    them."""
    commit, dirty = git_commit()
    return {"versions": versions(), "git_commit": commit,
            "git_dirty": dirty,
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec="seconds")}


def write_sweep_json(sweep, wall_time, rows):
    """sweep.json: the definition, the provenance and, once finished, the
    counts (and for --sample the success rate with its Wilson interval)."""
    rows = list(rows)
    data = {"scenario": str(sweep.scenario), "set": sweep.base,
            **sweep.definition, "keys": sweep.keys,
            "duration": sweep.duration, "keep_logs": sweep.keep_logs,
            "cases": len(sweep.cases),
            "finished": sum(r["status"] == "ok" for r in rows),
            "errors": sum(r["status"] == "error" for r in rows),
            "wall_time_s": None if wall_time is None else round(wall_time,
                                                                 3),
            **provenance()}
    if sweep.definition.get("mode") == "sample":
        data.update(success_figures(rows))
    _write_atomic(sweep.output / "sweep.json",
                  json.dumps(data, indent=2) + "\n")
    return data


# --------------------------------------------------------------------------
# The command line.


def add_command(subparsers):
    """Adds `ballbot sweep` to the `ballbot` parser."""
    sweep = subparsers.add_parser(
        "sweep", help="run many cases of a scenario in parallel (Dask)",
        description="Run a grid or a random sample of cases of a scenario, "
        "in parallel on a local Dask cluster or an existing one.")
    sweep.add_argument("scenario", help="scenario YAML file (or the name of "
                       "one in diagrams/)")
    sweep.add_argument("--set", dest="overrides", action="append",
                       default=[], metavar="KEY=VALUE",
                       help="override a scenario key in every case")
    sweep.add_argument("--grid", action="append", default=[],
                       metavar="KEY=V1,V2,...",
                       help="sweep a scalar key over these values (several "
                       "--grid: every combination)")
    sweep.add_argument("--sample", action="append", default=[],
                       metavar="KEY=LOW:HIGH",
                       help="draw a number key uniformly in [LOW, HIGH] "
                       "(with --runs)")
    sweep.add_argument("--runs", type=int, default=None,
                       help="number of --sample cases")
    sweep.add_argument("--seed", type=int, default=None,
                       help="random seed of --sample (default 0)")
    add_cluster_options(sweep)
    sweep.add_argument("--duration", type=float, default=None,
                       help="simulated seconds per case (default: the "
                       "scenario's)")
    sweep.add_argument("--output", type=Path, default=None,
                       help="output folder (default: runs/sweep_<scenario "
                       "name>)")
    sweep.add_argument("--ladder", default=None, metavar="KEY",
                       help="climb this --grid key from its smallest value "
                       "for each combination of the others, stopping at "
                       "the first case that stays up")
    sweep.add_argument("--keep-logs", action="store_true",
                       help="also keep each case's log.npz, replay.html "
                       "and plots")
    sweep.add_argument("--quiet", action="store_true",
                       help="no progress bar, no closing lines")
    sweep.set_defaults(handler=command)


def add_cluster_options(parser):
    """--workers and --scheduler, for sweep and report."""
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes (default: the cores)")
    parser.add_argument("--scheduler", default=None,
                        metavar="tcp://HOST:PORT",
                        help="run on this Dask scheduler's workers instead "
                        "of a local cluster")


def check_cluster_options(args):
    """--workers N > 0, and not together with --scheduler."""
    if args.workers is not None and args.workers < 1:
        raise SweepError(f"ballbot: --workers {args.workers}: must be at "
                         "least 1")
    if args.workers is not None and args.scheduler:
        raise SweepError("ballbot: --workers is for the local cluster; the "
                         "scheduler's cluster has its own workers "
                         "(--scheduler)")


def cases_from_args(args):
    """The cases and the definition sweep.json records, from --grid or
    --sample/--runs/--seed; one-line SweepError for a wrong combination."""
    if args.grid and args.sample:
        raise SweepError("ballbot: --grid and --sample exclude each other "
                         "(one sweep is a grid or a random sample)")
    if not args.grid and not args.sample:
        raise SweepError("ballbot: sweep needs --grid KEY=V1,V2,... or "
                         "--sample KEY=LOW:HIGH with --runs N")
    if args.grid:
        for option in ("runs", "seed"):
            if getattr(args, option) is not None:
                raise SweepError(f"ballbot: --{option} is for --sample "
                                 "(a --grid sweep runs every combination)")
        grid = parse_grid(args.grid)
        return grid_cases(grid), {"mode": "grid", "grid": grid}
    ranges = parse_sample(args.sample)
    if args.runs is None or args.runs < 1:
        raise SweepError("ballbot: --sample needs --runs N (N >= 1)")
    seed = 0 if args.seed is None else args.seed
    if seed < 0:
        raise SweepError(f"ballbot: --seed {seed}: must be >= 0")
    return sample_cases(ranges, args.runs, seed), {
        "mode": "sample", "sample": {k: list(v) for k, v in ranges.items()},
        "runs": args.runs, "seed": seed}


def command(args):
    """`ballbot sweep`: exit 0 when every case ran (falls are results), 1
    when some case ended in an error (its row says which)."""
    check_cluster_options(args)
    cases, definition = cases_from_args(args)
    if args.ladder is not None:
        if definition["mode"] != "grid":
            raise SweepError("ballbot: --ladder climbs a --grid key; a "
                             "--sample sweep has no ladder")
        definition["ladder"] = args.ladder
    sweep = prepare_sweep(args.scenario, args.overrides, cases,
                          duration=args.duration, output=args.output,
                          keep_logs=args.keep_logs, definition=definition,
                          ladder=args.ladder)
    (result,) = run_sweeps([sweep], workers=args.workers,
                           scheduler=args.scheduler,
                           progress=not args.quiet)
    if not args.quiet:
        _print_closing(result)
    if result.errors:
        print(f"ballbot: {result.errors} of {len(result.rows)} cases ended "
              f"in an error (see {result.output / 'results.csv'})",
              file=sys.stderr)
        return 1
    return 0


def _print_closing(result):
    ran = len(result.rows) - result.skipped
    above = (f", {result.not_needed} not needed (a lower rung stayed up)"
             if result.not_needed else "")
    print(f"{len(result.rows)} cases: {ran} run, {result.skipped} already "
          f"done, {result.errors} errors{above}, in "
          f"{result.wall_time:.1f} s")
    if result.sweep.definition.get("mode") == "sample":
        s = success_figures(result.rows)
        if s["success_runs"]:
            low, high = s["success_interval"]
            print(f"success: {s['successes']}/{s['success_runs']} = "
                  f"{s['success_rate']:.3f} (95 % Wilson interval "
                  f"{low:.3f} to {high:.3f})")
    print(f"results in {result.output}/results.csv")


__all__ = ["CaseSpec", "Sweep", "SweepError", "SweepResult", "case_ids",
           "grid_cases", "open_client", "parse_grid", "parse_sample",
           "prepare_sweep", "run_case", "run_sweep", "run_sweeps",
           "sample_cases", "succeeded", "success_figures", "wilson_interval"]
