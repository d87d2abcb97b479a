"""The report's page and a run's replay.html in a real browser (headless
Chromium from Debian, `make browser-check`): they load with no script error
and every image of the report loads.

The report is a smoke version (--quick with 0.3 s runs): what is checked
is the page, not the numbers."""

from html.parser import HTMLParser
import subprocess

import pytest

from drake_ballbot.experiments.report import run_report

from chromium import Chromium, chromium_path
from conftest import BALLBOT, ROOT

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(chromium_path() is None, reason=(
        "no chromium: `make browser-check` installs Debian's package")),
]


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.sources = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.sources.append(dict(attrs)["src"])


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    out = tmp_path_factory.mktemp("pages")
    report = run_report(out / "report", quick=True, duration=0.3, workers=2,
                        progress=False)
    run = subprocess.run([str(BALLBOT), "run", "ball_hold", "--duration",
                          "0.5", "--output", str(out / "run"), "--quiet"],
                         capture_output=True, text=True, cwd=ROOT,
                         timeout=300)
    assert run.returncode == 0, run.stderr
    return {"report": report.index, "replay": out / "run" / "replay.html",
            "profile": out / "profile", "out": out}


def test_the_check_sees_a_broken_image_and_a_script_error(pages, tmp_path):
    """The checks below can fail: a page with a missing image and a
    throwing script is caught."""
    (tmp_path / "bad.html").write_text(
        '<html><body><img src="missing.png">'
        '<script>throw new Error("deliberate")</script></body></html>')
    with Chromium(pages["profile"]) as browser:
        page = browser.open((tmp_path / "bad.html").as_uri(), settle=0.5)
        widths = page.evaluate(
            "Array.from(document.images).map(i => i.naturalWidth)")
    assert any("deliberate" in e for e in page.exceptions)
    assert widths == [0]


def test_report_page_loads_with_every_image(pages):
    parser = _Images()
    parser.feed(pages["report"].read_text())
    assert len(parser.sources) >= 6
    with Chromium(pages["profile"]) as browser:
        page = browser.open(pages["report"].as_uri())
        images = page.evaluate(
            "Array.from(document.images).map(i => ({src: i.getAttribute("
            "'src'), complete: i.complete, width: i.naturalWidth}))")
        page.screenshot(pages["out"] / "report.png")
    assert page.errors == []
    assert page.failed_requests == []
    assert [i["src"] for i in images] == parser.sources
    broken = [i["src"] for i in images
              if not (i["complete"] and i["width"] > 0)]
    assert broken == []


def test_replay_page_loads_and_draws(pages):
    with Chromium(pages["profile"]) as browser:
        page = browser.open(pages["replay"].as_uri(), settle=5.0)
        canvases = page.evaluate("document.querySelectorAll('canvas')"
                                 ".length")
        webgl = page.evaluate(
            "Array.from(document.querySelectorAll('canvas')).some(c => "
            "!!(c.getContext('webgl2') || c.getContext('webgl')))")
        page.screenshot(pages["out"] / "replay.png")
    assert page.errors == []
    assert canvases >= 1 and webgl
