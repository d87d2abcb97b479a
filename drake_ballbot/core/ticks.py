"""When the 500 Hz controller systems compute: once per control tick, in
the order of the data flow.

Each of them holds its outputs in discrete state and computes them once per
tick, just before the tick and a little earlier than the systems that read
it (STAGES: the gait first, the WBIC at the tick itself).  The plant is
discrete, stepping at whole milliseconds, so in the last STAGE_LEAD * 4
before a tick its state does not change: every system sees exactly the
plant state the tick sees, with its inputs already computed for this tick,
and computes time-dependent outputs for the tick's time.  (The sensors and
the estimator, when a scenario has them, run earlier still: SAMPLE_LEAD
below.)  Outputs computed on demand would instead be
recomputed at every plant step and for every reader.
"""

import functools
import math
import time

STAGE_LEAD = 1e-5  # s
# The time before each controller tick at which the sensors are sampled and
# the estimator runs: the plant is discrete, so its state there is the one
# the controller would read at the tick, and the estimate is ready for it
# (no extra tick of delay; see docs/estimation.md, "Timing").
SAMPLE_LEAD = 1e-4  # s
STAGES = {"gait": 4, "reference": 3, "footholds": 2, "swing": 1, "wbic": 0}


def stage_offset(period, stage):
    """Offset of the stage's periodic update (period - its lead)."""
    lead = STAGES[stage] * STAGE_LEAD
    return period - lead if lead > 0 else 0.0


def declare_staged_update(system, period, stage, update, initialize=None):
    """Declares `system`'s once-per-tick update at its stage's offset (and
    at initialization: `initialize`, or `update` itself), with the counters
    `counted` keeps."""
    system.evaluations, system.compute_seconds = 0, 0.0
    system.DeclareInitializationDiscreteUpdateEvent(initialize or update)
    system.DeclarePeriodicDiscreteUpdateEvent(
        period, stage_offset(period, stage), update)


def tick_time(t, period):
    """The tick a stage computes for: the first multiple of `period` at or
    after t (t itself at initialization)."""
    return period * math.ceil(t / period - 1e-6)


# When True, every counted update also appends (simulated time, seconds) to
# its system's `call_log`, for the per-tick figures of benchmarks/ (off by
# default: a long run would keep a list growing for nothing).
RECORD_CALLS = False


def counted(update):
    """Decorates a system's update: counts its evaluations and the seconds
    it takes (system.evaluations, system.compute_seconds, and with
    RECORD_CALLS system.call_log), for the once-per-tick test and
    benchmarks/ball_timing.py.  The time logged is that of the update's
    first argument when it is a context (NaN otherwise)."""
    @functools.wraps(update)
    def wrapper(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return update(self, *args, **kwargs)
        finally:
            seconds = time.perf_counter() - start
            self.evaluations = getattr(self, "evaluations", 0) + 1
            self.compute_seconds = (getattr(self, "compute_seconds", 0.0)
                                    + seconds)
            if RECORD_CALLS:
                if not hasattr(self, "call_log"):
                    self.call_log = []
                clock = getattr(args[0], "get_time", None)
                self.call_log.append(
                    (clock() if clock else math.nan, seconds))
    return wrapper
