"""The replay shows the robot: a short run's replay.html, opened in headless
Chromium (`make browser-check`), has the robot and the ball in the frame at
the start and after 10 s of the recording, told apart by the colours of
their materials (the ball's orange, the robot's red thighs and dark motors
and feet).  The camera follows the trunk: without that, the robot rolling
the circle leaves the middle of the picture.

Run alone, `python tests/test_replay_view.py REPLAY.html DIR` writes the two
screenshots (replay_start.png, replay_10s.png) into DIR, as docs/ has them.
"""

from pathlib import Path
import subprocess
import sys
import time

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from chromium import Chromium, chromium_path  # noqa: E402
from conftest import BALLBOT, ROOT  # noqa: E402

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(chromium_path() is None, reason=(
        "no chromium: `make browser-check` installs Debian's package")),
]

TIMES = {"start": 0.0, "10s": 10.0}
# Parts of the frame (780 x 493 in headless Chromium) their materials cover.
MIN_BALL = 0.05
MIN_ROBOT = 0.0015
# The robot's pixels stay in the middle of the picture (fractions of its
# width and height): the camera follows it.
MIDDLE_X = (0.3, 0.7)
MIDDLE_Y = (0.15, 0.75)


def capture(replay, folder, times=TIMES, profiles=None):
    """Screenshots of the replay paused at each recording time, {name:
    path}; the page's script errors with them."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    shots = {}
    with Chromium(Path(profiles or folder / "profiles")) as browser:
        page = browser.open(Path(replay).resolve().as_uri(), settle=4.0)
        page.evaluate("viewer.gui.domElement.style.display = 'none'; 0")
        for name, t in times.items():
            page.evaluate(f"viewer.animator.pause(); "
                          f"viewer.animator.seek({t}); 0")
            time.sleep(1.0)   # frames rendered: the camera has followed
            shots[name] = folder / f"replay_{name}.png"
            page.screenshot(shots[name])
    return shots, page.errors


def colour_masks(png):
    """(ball, robot) boolean pictures: the ball's orange (lit to yellow,
    shaded to brown), and the robot's red thighs and black motors and feet
    (Meshcat's controls, also black, are hidden while capturing)."""
    from PIL import Image
    image = Image.open(png)
    hue, saturation, value = (np.asarray(c, dtype=float) / 255.0
                              for c in image.convert("HSV").split())
    hue = hue * 360.0
    rgb = np.asarray(image.convert("RGB"), dtype=float) / 255.0
    ball = ((hue >= 15) & (hue <= 55) & (saturation >= 0.3)
            & (value >= 0.35))
    red = (((hue <= 12) | (hue >= 345)) & (saturation >= 0.5)
           & (value >= 0.25))
    black = rgb.max(axis=2) < 0.05   # the shadowed ground is above 0.06
    return ball, red | black


def colour_fractions(png):
    """(ball, robot): the parts of the picture in their colours."""
    ball, robot = colour_masks(png)
    return float(ball.mean()), float(robot.mean())


def robot_centre(png):
    """Where the robot's pixels are, on average: (x, y) as fractions of
    the picture's width and height."""
    _, robot = colour_masks(png)
    ys, xs = np.nonzero(robot)
    height, width = robot.shape
    return float(xs.mean() / width), float(ys.mean() / height)


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    run = subprocess.run([str(BALLBOT), "run", "ball_circle", "--duration",
                          "10.5", "--output", str(out / "run"), "--quiet",
                          "--set", "output.plots=false"],
                         capture_output=True, text=True, cwd=ROOT,
                         timeout=900)
    assert run.returncode == 0, run.stderr
    return out


def test_robot_and_ball_fill_the_frame_at_the_start_and_after_10_s(replay):
    shots, errors = capture(replay / "run" / "replay.html", replay / "shots")
    assert errors == []
    for name, png in shots.items():
        ball, robot = colour_fractions(png)
        assert ball >= MIN_BALL, (name, ball, robot)
        assert robot >= MIN_ROBOT, (name, ball, robot)
        x, y = robot_centre(png)
        assert MIDDLE_X[0] <= x <= MIDDLE_X[1], (name, x)
        assert MIDDLE_Y[0] <= y <= MIDDLE_Y[1], (name, y)


def test_the_check_fails_when_the_camera_looks_elsewhere(replay, tmp_path):
    """The same page with the camera turned to the sky and with it far
    away: the robot and the ball are not seen, so the test above can
    fail."""
    page = (replay / "run" / "replay.html").read_text()
    away = {"sky": "viewer.controls.target.y += 40;",
            "far": "viewer.camera.position.multiplyScalar(8);"}
    for name, script in away.items():
        moved = tmp_path / f"{name}.html"
        moved.write_text(page.replace(
            "</body>", "<script>setTimeout(() => { " + script
            + " viewer.set_dirty(); }, 2500);</script></body>"))
        shots, _ = capture(moved, tmp_path / name, {"start": 0.0},
                           profiles=tmp_path / "profiles")
        ball, robot = colour_fractions(shots["start"])
        assert ball < MIN_BALL or robot < MIN_ROBOT, (name, ball, robot)


if __name__ == "__main__":
    shots, errors = capture(sys.argv[1], sys.argv[2])
    for name, png in shots.items():
        print(png, "ball %.3f robot %.4f" % colour_fractions(png),
              "robot at x %.2f y %.2f" % robot_centre(png))
    print("script errors:", errors)
