"""Waypoints: the CSV file a `reference.kind: waypoints` path follows,
read once for the scenario's checks and once for the path (control's
paths.py) and the replay's drawing."""

import csv

import numpy as np


def read_waypoints(path):
    """Rows (t, x, y) of a CSV file with a header naming t, x, y (x, y in
    the world frame, t from the path's start time).  Raises ValueError with
    a one-line reason for anything else."""
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = [name.strip() for name in next(reader, [])]
            if not {"t", "x", "y"} <= set(header):
                raise ValueError(f"{path}: the header must name columns "
                                 "t,x,y")
            columns = [header.index(name) for name in ("t", "x", "y")]
            rows = []
            for line, row in enumerate(reader, start=2):
                if not any(cell.strip() for cell in row):
                    continue
                if len(row) != len(header):
                    raise ValueError(f"{path}: line {line} has {len(row)} "
                                     f"values, the header {len(header)}")
                try:
                    values = [float(row[c]) for c in columns]
                except ValueError:
                    raise ValueError(f"{path}: line {line}: not numbers: "
                                     f"{','.join(row)}") from None
                if not all(np.isfinite(values)):
                    raise ValueError(f"{path}: line {line}: values must be "
                                     "finite")
                rows.append(values)
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot be read ({e})") from None
    rows = np.array(rows).reshape(-1, 3)
    if rows.shape[0] < 2:
        raise ValueError(f"{path}: needs at least two waypoints")
    if np.any(np.diff(rows[:, 0]) <= 0):
        raise ValueError(f"{path}: waypoint times must increase")
    return rows
