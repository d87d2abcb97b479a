"""YAML as the scenario files are read: PyYAML's safe loader, but with
1e-4 read as a number (YAML 1.2) rather than as a string (YAML 1.1 wants
1.0e-4)."""

import re

import yaml


class _Loader(yaml.SafeLoader):
    """PyYAML's SafeLoader, but reading 1e-4 as a number (YAML 1.2) rather
    than as the string '1e-4' (YAML 1.1 wants 1.0e-4)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"""),
    list("-+0123456789"))


def parse_yaml(text):
    """The value of a YAML text, numbers such as 1e-4 included."""
    return yaml.load(text, Loader=_Loader)
