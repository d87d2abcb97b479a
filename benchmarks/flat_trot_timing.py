"""Timing of a 10 s flat trot: the figures of benchmarks/ball_timing.py
(real-time factor, MPC solve and WBIC tick times, each controller system's
share of the wall time, the controller's compute per tick, and the
controller and the plant against the plant's step cost) on
diagrams/flat_trot.yaml.

    python benchmarks/flat_trot_timing.py [--duration S] [--set KEY=VALUE ...]

Prints figures; asserts nothing.  Run it with nothing else running.
"""

import sys

import ball_timing

if __name__ == "__main__":
    sys.exit(ball_timing.main(["--scenario", "flat_trot", *sys.argv[1:]]))
