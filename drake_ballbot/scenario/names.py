"""Scenario names and files: `ballbot run ball_line` means the scenario
shipped in diagrams/, a path means the user's file (relative to the current
folder), and a waypoints file is relative to its scenario file."""

from pathlib import Path

from drake_ballbot.core import resources


def diagrams_dir():
    """The shipped scenarios' folder (diagrams/ in the checkout, or inside
    the installed package)."""
    return resources.diagrams_dir()


def scenario_files(directory=None):
    """The scenario files of `directory` (default: the shipped ones),
    sorted by name."""
    return sorted(Path(directory or diagrams_dir()).glob("*.yaml"))


def resolve_scenario_path(text):
    """A path to a file (relative to the current folder), else a name in
    diagrams/ (with or without .yaml)."""
    path = Path(text)
    if path.is_file():
        return path
    if path.parent == Path("."):
        name = text if text.endswith(".yaml") else f"{text}.yaml"
        shipped = diagrams_dir() / name
        if shipped.is_file():
            return shipped
    return path  # load_scenario reports it missing


def waypoints_path(scenario):
    """The waypoints CSV, resolved against the scenario file's folder."""
    path = Path(scenario.reference.waypoints_file)
    if not path.is_absolute():
        path = Path(scenario.source_dir) / path
    return path
