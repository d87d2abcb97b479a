"""A run's scenario.yaml: the scenario as it ran, every key its kinds use
written out, so that `ballbot run RUN/scenario.yaml` reruns it.

    scenario_text(scenario, waypoints_file=None) -> YAML text
    write_scenario(scenario, folder) -> the path of folder/scenario.yaml

Values load back exactly (floats as Python's shortest repr, which reads
back to the same double).  A value that a rule of with_kind_defaults gave
(scenario.rule_defaults) has the rule in a comment on its line; written
out, it is set, so a rerun with an edited ball.radius (or ball.kind,
controller.kind, reference.kind) keeps it: the header says so.  Keys the
kinds do not use (scenario/kinds.py) are left out.
"""

import dataclasses as dc
from pathlib import Path
import shutil

import yaml

from drake_ballbot.scenario.kinds import is_unused, unused_keys
from drake_ballbot.scenario.names import waypoints_path
from drake_ballbot.scenario.schema import NOT_FROM_YAML

SCENARIO_FILE = "scenario.yaml"
# Comments on keys whose meaning a rerun depends on.
NOTES = {
    "seed": "every random draw of the run (noise, biases, faults)",
    "duration": "simulated seconds, as run (--duration included)",
}
INDENT = "  "

HEADER = """\
# The scenario as it ran ({name}), every key its kinds use written out:
# `ballbot run THIS_FOLDER/{where} --output DIR` reruns it, bit for bit
# on the same versions (run.json beside it says which ran it, and how).
# Keys that the chosen kinds (ball.kind, reference.kind, estimation.kind,
# controller.kind) do not use are left out.
# A value marked "default for ..." or "the baseline's default ..." came
# from a rule of with_kind_defaults (drake_ballbot/scenario/controller.py)
# that picks defaults by the ball's kind and radius and the controller's
# kind.  Written here it is set explicitly: a rerun with an edited
# ball.radius, ball.kind or controller.kind does NOT apply the rule
# again.  Delete a marked line to get the rule's value for the edited
# scenario.
"""


def scenario_text(scenario, waypoints_file=None):
    """The YAML text of `scenario` with the header; `waypoints_file`
    replaces reference.waypoints_file (the copy beside the file)."""
    # The name first: it says which scenario this was.
    data = {"name": scenario.name}
    data.update((f.name, getattr(scenario, f.name))
                for f in dc.fields(scenario)
                if f.name not in (*NOT_FROM_YAML, "name"))
    if waypoints_file is not None and scenario.reference.kind == "waypoints":
        data["reference"] = dc.replace(scenario.reference,
                                       waypoints_file=waypoints_file)
    lines = []
    notes = {**scenario.rule_defaults, **NOTES}
    _emit(data, "", 0, lines, unused_keys(scenario), notes)
    header = HEADER.format(name=scenario.name or "unnamed",
                           where=SCENARIO_FILE)
    return header + "\n".join(lines) + "\n"


def write_scenario(scenario, folder):
    """Writes folder/scenario.yaml and, for a waypoints path, a copy of its
    CSV beside it (the file names the copy, so that the folder is enough to
    rerun).  Returns the path written."""
    folder = Path(folder)
    waypoints = None
    if scenario.ball is not None and scenario.reference.kind == "waypoints":
        source = waypoints_path(scenario)
        waypoints = source.name
        if source.resolve() != (folder / waypoints).resolve():
            shutil.copyfile(source, folder / waypoints)
    path = folder / SCENARIO_FILE
    path.write_text(scenario_text(scenario, waypoints_file=waypoints))
    return path


def _emit(data, prefix, depth, lines, unused, rules):
    """Appends the lines of mapping `data` (field name -> value; dataclass
    values are sections) at `depth`; `rules` {dotted key: comment}."""
    pad = INDENT * depth
    for name, value in data.items():
        key = f"{prefix}{name}"
        if is_unused(key, unused) is not None:
            continue
        if dc.is_dataclass(value):
            lines.append(f"{pad}{name}:")
            _emit(_fields(value), key + ".", depth + 1, lines, unused,
                  rules)
        elif (isinstance(value, list) and value
              and dc.is_dataclass(value[0])):
            lines.append(f"{pad}{name}:")
            for item in value:
                # `- ` opens each item; its keys line up after it.
                item_lines = []
                _emit(_fields(item), f"{key}.", depth + 2, item_lines,
                      unused, {})
                first = item_lines[0].lstrip()
                lines.append(f"{pad}{INDENT}- {first}")
                lines.extend(item_lines[1:])
        else:
            comment = f"  # {rules[key]}" if key in rules else ""
            lines.append(f"{pad}{name}: {scalar_text(value)}{comment}")


def _fields(value):
    """{field name: value} of a dataclass instance, in schema order."""
    return {f.name: getattr(value, f.name) for f in dc.fields(value)}


def scalar_text(value):
    """One value as YAML on one line: numbers as repr (1.0e-05 with the
    dot YAML 1.1 needs), strings quoted where YAML would read them as
    something else, lists in flow style."""
    text = yaml.safe_dump(value, default_flow_style=True,
                          width=float("inf"), allow_unicode=True)
    text = text.rstrip("\n")
    if text.endswith("\n..."):
        text = text[:-4]
    return text
