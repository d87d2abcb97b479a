# One command sets everything up and runs something:
#   make demo        the main demo (ball_circle), outputs in runs/ball_circle/
#   make test        lint, then the test suite (fast; what CI runs)
#   make lint        ruff over the project's own files (pyproject [tool.ruff])
#   make acceptance  the slow acceptance runs (the issues' figures)
#   make bench       timing figures (benchmarks/), the sweep's speed-up too
#   make report-quick  the paper's experiments, short versions (a few minutes)
#   make report      the paper's experiments in full, runs/report/index.html,
#                    and their tables into docs/results.md (between its
#                    markers)
#   make browser-check  the report's page and a replay in headless Chromium:
#                    the replay frames the robot (installs Debian's chromium
#                    when missing)
#   make diagram     docs/diagram.svg and docs/ports.md from the code that
#                    builds the closed loop (installs Debian's graphviz when
#                    missing, for its `dot`)
#   make mutation    mutation testing (mutmut 3, pyproject [tool.mutmut]):
#                    run/metrics.py, experiments/paired.py, report_tables.py
#                    and ladder_tables.py mutated one change at a time
#                    against their fast tests (test_metrics, test_paired,
#                    test_report_tables, test_ladder), in
#                    runs/mutants; then the survivors (mutmut results;
#                    `mutmut show NAME` prints one).  About 40 min on 2 cores
# Each creates .venv (with a Python >= 3.12 found by scripts/find_python.sh)
# and installs the package into it when missing or out of date.

VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test lint acceptance bench report report-quick browser-check venv \
	diagram mutation clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || { PYTHON=$$(scripts/find_python.sh) && \
		echo "creating $(VENV) with $$PYTHON" && \
		"$$PYTHON" -m venv $(VENV); }
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/ballbot run diagrams/ball_circle.yaml

test: lint
	$(PY) -m pytest -q

# The folders of the project's own Python files.
LINT_PATHS := drake_ballbot tests examples benchmarks models scripts

lint: $(STAMP)
	$(VENV)/bin/ruff check $(LINT_PATHS)

acceptance: $(STAMP)
	$(PY) -m pytest -q -m slow

bench: $(STAMP)
	$(PY) benchmarks/flat_trot_timing.py
	$(PY) benchmarks/ball_timing.py --duration 10
	$(PY) benchmarks/sweep_speedup.py

report-quick: $(STAMP)
	$(VENV)/bin/ballbot report --quick

report: $(STAMP)
	$(VENV)/bin/ballbot report --readme docs/results.md

mutation: $(STAMP)
	$(VENV)/bin/mutmut run
	$(VENV)/bin/mutmut results

browser-check: $(STAMP)
	@command -v chromium >/dev/null 2>&1 || { \
		echo "installing Debian's chromium (apt-get)"; \
		apt-get update -q && DEBIAN_FRONTEND=noninteractive \
		apt-get install -y -q --no-install-recommends chromium; }
	$(PY) -m pytest -q -m slow tests/test_browser.py tests/test_replay_view.py

# The scenario with every part there is (sensors, estimator, latency,
# motors); the .dot it writes beside the SVG is not kept in docs/.
diagram: $(STAMP)
	@command -v dot >/dev/null 2>&1 || { \
		echo "installing Debian's graphviz (apt-get)"; \
		apt-get update -q && DEBIAN_FRONTEND=noninteractive \
		apt-get install -y -q --no-install-recommends graphviz; }
	$(VENV)/bin/ballbot diagram ball_circle_sensors --output docs/diagram.svg \
		--ports docs/ports.md
	rm -f docs/diagram.dot

clean:
	rm -rf $(VENV) runs .pytest_cache
