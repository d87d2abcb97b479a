"""Where a result came from: versions, the git commit, the machine, and a
run's own record (run.json beside its summary.json).

    versions() -> {name: version}
    git_commit() -> (commit, dirty) or (None, None)
    machine() -> {platform, machine, cpu_count, ...}
    RunStart(command, scenario_file, ...)   taken as a run starts
    run_record(start, scenario) -> the dict of run.json

Nothing here raises for want of git or of a package's metadata: what
cannot be known is recorded as null.
"""

import dataclasses as dc
import datetime
import importlib.metadata
import json
import os
from pathlib import Path
import platform
import subprocess
import time
import typing

# The checkout holding the package (for the git commit); an installed
# package sits in site-packages, which has no .git, and records no commit.
PACKAGE_ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "drake-ballbot"
# The distributions whose versions a record names.
VERSIONED = (PACKAGE, "drake", "numpy", "numba", "dask", "distributed")
GIT_TIMEOUT_S = 10


def versions():
    """{python, drake-ballbot, drake, numpy, numba, dask, distributed}:
    the versions of what produced a result (null when not installed)."""
    out = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def git_commit(root=None):
    """(commit, dirty) of the checkout at `root` (default: the package's),
    or (None, None) outside a git checkout or without a working git.
    `dirty`: tracked files differ from the commit."""
    root = Path(root or PACKAGE_ROOT)
    if not (root / ".git").exists():   # a folder, or a worktree's file
        return None, None

    def git(*args):
        return subprocess.run(["git", "-C", str(root), *args],
                              capture_output=True, text=True,
                              timeout=GIT_TIMEOUT_S)
    try:
        head = git("rev-parse", "HEAD")
        status = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None, None
    if head.returncode != 0 or status.returncode != 0:
        return None, None
    return head.stdout.strip(), bool(status.stdout.strip())


def machine():
    """The machine a run ran on: OS and architecture, CPU count, the
    cores this process may use."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:   # not on Linux
        usable = os.cpu_count()
    return {"platform": platform.platform(), "machine": platform.machine(),
            "processor": platform.processor() or None,
            "cpu_count": os.cpu_count(), "cpus_usable": usable}


def now():
    """The current time, UTC, ISO 8601 to the second."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="seconds")


@dc.dataclass
class RunStart:
    """What a run was given, taken as it starts (run_record adds the rest
    when its folder is written).

    Args:
        command: the command line as a list of words.
        scenario_file: the scenario file it loaded.
        overrides: the `--set KEY=VALUE` strings, in order.
        duration: simulated seconds asked (None: the scenario's).
        extra: more keys for run.json (a sweep's case: the sweep, its id).
    """
    command: list
    scenario_file: str
    overrides: list = dc.field(default_factory=list)
    duration: typing.Optional[float] = None
    extra: dict = dc.field(default_factory=dict)
    start_time: str = dc.field(default_factory=now)
    clock: float = dc.field(default_factory=time.perf_counter)


def run_record(start, scenario):
    """run.json's content: what the run was given (`start`, a RunStart),
    its seed, and what and where it ran with; wall_time_s is from the start
    to now (loading, building, the simulation and the files written
    before run.json)."""
    commit, dirty = git_commit()
    record = {
        "command": list(start.command),
        "scenario_file": str(Path(start.scenario_file).resolve()),
        "overrides": list(start.overrides),
        "duration_s": start.duration,
        # Every random draw of the run comes from this seed
        # (core/seeds.stream_seed); scenario.yaml holds it too.
        "seeds": {"seed": scenario.seed},
        "package": {"name": PACKAGE, "version": versions()[PACKAGE]},
        "git": None if commit is None else {"commit": commit,
                                            "dirty": dirty},
        "versions": versions(),
        "machine": machine(),
        "start_time": start.start_time,
        "wall_time_s": round(time.perf_counter() - start.clock, 3),
    }
    record.update(start.extra)
    return record


def run_record_text(record):
    """run.json's text: indented, one key a line."""
    return json.dumps(record, indent=2) + "\n"
