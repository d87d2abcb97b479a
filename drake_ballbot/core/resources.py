"""The files the package ships: the robot model (models/) and the scenarios
(diagrams/), read through importlib.resources.

In the checkout they are the top-level folders `models/` and `diagrams/`;
pyproject.toml maps them as the packages `drake_ballbot.models` and
`drake_ballbot.diagrams`, so that an editable install reads the checkout's
folders and a wheel carries copies inside the package.
"""

from importlib import resources
from pathlib import Path

MODELS = "drake_ballbot.models"
DIAGRAMS = "drake_ballbot.diagrams"


def package_folder(package):
    """The folder of a data package on disk (Drake's parser and the
    scenario loader need real paths; a zipped install is not supported)."""
    return Path(str(resources.files(package)))


def models_dir():
    return package_folder(MODELS)


def diagrams_dir():
    return package_folder(DIAGRAMS)


def model_file(name="mini_cheetah.urdf"):
    """A file of models/, e.g. the robot's URDF."""
    return models_dir() / name
