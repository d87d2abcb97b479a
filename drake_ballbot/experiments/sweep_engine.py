"""The Dask engine: a sweep's cases run in parallel on a LocalCluster (one
single-threaded worker process per core) or on an existing cluster, as
many in flight as the cluster has threads, longest first, ladders climbed
rung by rung.

A case is sent to a worker as plain data (a CaseSpec: the scenario's path
and its override strings): the worker loads, builds and simulates it there,
because pydrake Systems, Contexts and Simulators do not pickle.  It sends
back the summary and, with keep_logs, the bytes of the files `ballbot run`
writes, so that a cluster needs no shared file system for the outputs (its
workers do need this package).  The parent writes DIR/cases/<id>/ as each
case finishes, summary.json last: a case whose summary.json exists is
finished, and a rerun into the same DIR skips it.
"""

import contextlib
import dataclasses as dc
import json
import logging
import os
from pathlib import Path
import sys
import tempfile
import time
import traceback

from drake_ballbot.core.jit import compile_kernels
from drake_ballbot.experiments.sweep_cases import (
    Sweep,
    SweepError,
    prepare_sweep,
)
from drake_ballbot.experiments.sweep_results import (
    case_row,
    one_line,
    read_summary,
    succeeded,
    write_atomic,
    write_results_csv,
    write_sweep_json,
)
from drake_ballbot.run.logs import configure_drake_logs
from drake_ballbot.run.scenarios import load_scenario

CONNECT_TIMEOUT_S = 5     # an unreachable --scheduler is reported this fast
WORKER_WAIT_S = 30        # for a first worker to join a --scheduler
RETRIES = 1               # Dask's retries of a case that raised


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
                         f"({one_line(e)})") from None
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
    {name: bytes}}: the record `ballbot run` writes (scenario.yaml,
    run.json) and, with keep_logs, the log, replay and plots, written by
    the same writer into a scratch folder."""
    from drake_ballbot.run.outputs import write_outputs, write_record
    from drake_ballbot.run.provenance import RunStart
    from drake_ballbot.run.simulation import make_meshcat, simulate

    configure_drake_logs()   # BALLBOT_DRAKE_LOG reaches the workers
    start = RunStart(command=spec.command(), scenario_file=spec.scenario,
                     overrides=list(spec.overrides), duration=spec.duration,
                     extra={"sweep": dict(spec.sweep)})
    scenario = load_scenario(spec.scenario, list(spec.overrides))
    meshcat = None
    if not spec.keep_logs:
        scenario.output.replay = False
        scenario.output.plots = False
    elif scenario.output.replay:
        meshcat = make_meshcat()
    result = simulate(scenario, duration=spec.duration, meshcat=meshcat)
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        if spec.keep_logs:
            write_outputs(result, scratch, meshcat, start=start)
        else:
            write_record(result, scratch, start)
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
        ladder: a swept key climbed per ladder (see sweep_cases).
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
    if todo:
        # Once here, into numba's disk cache, rather than in every worker at
        # once: the workers then load the kernels.
        compile_kernels()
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
                state.rows[case_id] = case_row(case_id, values, summary)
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
        write_atomic(folder / "summary.json",
                      json.dumps(output["summary"], indent=2) + "\n")
        return self._add(case_row(case_id, values, output["summary"]))

    def store_error(self, case_id, values, error):
        folder = self.sweep.output / "cases" / case_id
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "error.txt").write_text("".join(
            traceback.format_exception(error)))
        return self._add(case_row(case_id, values, {}, error=one_line(error)))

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
