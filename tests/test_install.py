"""The package installs like any other: the wheel built from the project,
installed (not editable) into a new environment, gives a `ballbot` that
lists the shipped scenarios and runs one from an empty folder, reading the
model and the scenarios from inside the installed package, while a user's
scenario file and --output resolve against the current folder.

To stay cheap the wheel is built without build isolation (with the dev
environment's setuptools) and the new environment borrows this one's
installed dependencies (drake, numpy, ...) through a .pth file instead of
downloading them: what is tested is the package itself."""

import json
from pathlib import Path
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import venv

import pytest

from drake_ballbot.core import jit

from conftest import ROOT

# What a source distribution of the project holds (the rest of the
# checkout, tests and docs, is not the package's).
SOURCES = ("pyproject.toml", "README.md", "drake_ballbot", "models",
           "diagrams")


def test_the_wheel_lists_every_package_folder():
    """pyproject.toml's packages: every folder of drake_ballbot/ with an
    __init__.py (a subpackage left out would be missing from the wheel)
    and the two data packages."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    listed = set(config["tool"]["setuptools"]["packages"])
    folders = {".".join(path.parent.relative_to(ROOT).parts)
               for path in (ROOT / "drake_ballbot").rglob("__init__.py")}
    assert listed == folders | {"drake_ballbot.models",
                                "drake_ballbot.diagrams"}

def _run(args, cwd, timeout=600):
    result = subprocess.run([str(a) for a in args], cwd=cwd,
                            capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, (args, result.stdout, result.stderr)
    return result


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(the new environment's bin folder, an empty working folder)."""
    base = tmp_path_factory.mktemp("install")
    source = base / "source"
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, source / name, ignore=shutil.ignore_patterns(
                "__pycache__", "*.pyc", "*.egg-info"))
        else:
            source.mkdir(exist_ok=True)
            shutil.copy2(path, source / name)
    wheels = base / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
          "--no-build-isolation", "--wheel-dir", wheels, source], cwd=base)
    (wheel,) = wheels.glob("drake_ballbot-*.whl")

    env = base / "env"
    venv.EnvBuilder(with_pip=False).create(env)
    env_python = env / "bin" / "python"
    purelib = Path(_run([env_python, "-c", "import sysconfig; print("
                         "sysconfig.get_paths()['purelib'])"],
                        cwd=base).stdout.strip())
    # This environment's dependencies, after the new one's own packages.
    (purelib / "borrowed_dependencies.pth").write_text(
        sysconfig.get_paths()["purelib"] + "\n")
    _run([sys.executable, "-m", "pip", "--python", env_python, "install",
          "--quiet", "--no-deps", "--no-index", wheel], cwd=base)
    empty = base / "empty"
    empty.mkdir()
    return env / "bin", empty, purelib


def test_the_installed_package_is_the_wheel_not_the_checkout(installed):
    bin_dir, empty, purelib = installed
    script = ("import drake_ballbot.core.resources as r\n"
              "import drake_ballbot.world.scene\n"
              "from drake_ballbot.core import robot\n"
              "print(r.__file__, r.diagrams_dir(), robot.URDF_PATH)\n")
    out = _run([bin_dir / "python", "-c", script], cwd=empty).stdout.split()
    for path in out:
        assert Path(path).is_relative_to(purelib), out
    assert (Path(out[1]) / "ball_circle.yaml").is_file()
    assert Path(out[2]).is_file()


def test_ballbot_lists_and_runs_from_an_empty_folder(installed):
    bin_dir, empty, _ = installed
    listing = _run([bin_dir / "ballbot", "list"], cwd=empty).stdout
    names = [line.split()[0] for line in listing.splitlines()]
    assert names == sorted(p.stem for p in (ROOT / "diagrams").glob(
        "*.yaml"))
    assert "invalid" not in listing   # every scenario loads, waypoints too

    first = _run([bin_dir / "ballbot", "run", "ball_circle", "--duration",
                  "1", "--quiet", "--set", "output.plots=false"], cwd=empty)
    run = empty / "runs" / "ball_circle"   # the default output, here
    summary = json.loads((run / "summary.json").read_text())
    assert summary["sim_time_s"] == pytest.approx(1.0, abs=1e-6)
    assert summary["on_ball"] is True
    assert (run / "replay.html").stat().st_size > 100_000
    if jit.JIT_DISABLED:
        return
    # The installed kernels compile once, saying so on one line, into a
    # cache the next run loads.
    compiling = [line for line in first.stderr.splitlines()
                 if line.startswith("numba: compiling")]
    assert len(compiling) == 1 and " done in " in compiling[0], first.stderr
    again = _run([bin_dir / "ballbot", "run", "ball_circle", "--duration",
                  "0.1", "--quiet", "--set", "output.plots=false", "--set",
                  "output.replay=false"], cwd=empty)
    assert "numba" not in again.stderr, again.stderr


def test_a_user_scenario_and_output_resolve_in_the_current_folder(
        installed):
    bin_dir, empty, _ = installed
    folder = empty / "mine"
    folder.mkdir()
    (folder / "ball_line.yaml").write_text(
        "description: my own, not the shipped one\nduration: 0.2\n")
    _run([bin_dir / "ballbot", "run", "ball_line.yaml", "--output", "here",
          "--quiet", "--set", "output.replay=false", "--set",
          "output.plots=false"], cwd=folder)
    summary = json.loads((folder / "here" / "summary.json").read_text())
    assert summary["scenario"] == "ball_line"
    assert summary["sim_time_s"] == pytest.approx(0.2, abs=1e-6)
    assert summary["on_ball"] is None   # flat ground: the user's file
