"""A sweep's cases: parsed from --grid / --sample, given stable ids, and
checked (every case's scenario loaded) before anything runs.

    grid_cases({key: values}), sample_cases({key: (low, high)}, runs, seed)
    prepare_sweep(scenario, base, cases, ...) -> Sweep
"""

import dataclasses as dc
import hashlib
import itertools
import json
import math
import os
from pathlib import Path
import sys

import numpy as np
import yaml

from drake_ballbot.run.scenarios import load_scenario
from drake_ballbot.scenario.names import resolve_scenario_path
from drake_ballbot.scenario.yaml_text import parse_yaml


class SweepError(ValueError):
    """Bad sweep input; the message is one line meant for the user (the
    `ballbot` command prints it and exits with status 2)."""


@dc.dataclass(frozen=True)
class CaseSpec:
    """One case as plain data: everything a worker needs to run it, and
    `sweep`, what the case's run.json says of its sweep (the command line,
    the folder, the case id, a --sample's seed)."""
    case: str
    scenario: str
    overrides: tuple
    duration: float | None
    keep_logs: bool
    sweep: dict = dc.field(default_factory=dict, compare=False)

    def command(self):
        """The `ballbot run` command line that runs this case alone."""
        words = ["ballbot", "run", self.scenario]
        for override in self.overrides:
            words += ["--set", override]
        if self.duration is not None:
            words += ["--duration", f"{self.duration!r}"]
        return words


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
    ladder: str | None = None    # a swept key climbed per ladder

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
        sweep = {"command": list(sys.argv), "folder": str(
            self.output.resolve()), "case": case_id,
            "mode": self.definition.get("mode")}
        if "seed" in self.definition:
            sweep["sample_seed"] = self.definition["seed"]
        return CaseSpec(case=case_id, scenario=str(self.scenario.resolve()),
                        overrides=tuple(overrides), duration=self.duration,
                        keep_logs=self.keep_logs, sweep=sweep)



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
        value = parse_yaml(token)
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
