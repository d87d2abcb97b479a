"""Drake's log, as the package's commands show it.

pydrake sends Drake's C++ log (spdlog) into Python's `logging`, as the
logger "drake", and sets spdlog's threshold from that logger's level.  The
`ballbot` command (and every sweep worker) decides with
`configure_drake_logs`:

- by default only Drake's errors are shown: its warnings are about models
  and options this package has chosen on purpose;
- `--verbose`, or the environment variable BALLBOT_DRAKE_LOG=warning (or
  info, debug), shows them, one line each on stderr: `drake WARNING: ...`;
- the lines in QUIET_DRAKE_MESSAGES never, they say nothing to a user.

From Python (`simulate` in a script or a notebook) nothing is configured:
the logger "drake" is the caller's, as pydrake leaves it.
"""

import logging
import os
import sys

DRAKE_LOG_ENV = "BALLBOT_DRAKE_LOG"
LEVELS = {"debug": logging.DEBUG, "info": logging.INFO,
          "warning": logging.WARNING, "error": logging.ERROR}
DEFAULT_LEVEL = logging.ERROR
VERBOSE_LEVEL = logging.INFO

QUIET_DRAKE_MESSAGES = (
    "Rigid (non-deformable) half spaces",  # no deformables here
    "Meshcat listening for connections",   # printed by us when it matters
)


class LogLevelError(ValueError):
    """A BALLBOT_DRAKE_LOG that is not a level (one line, exit 2)."""


class _DropMessages(logging.Filter):
    def filter(self, record):
        return not record.getMessage().startswith(QUIET_DRAKE_MESSAGES)


class _DrakeHandler(logging.Handler):
    """Drake's lines on stderr as `drake LEVEL: message`, written to the
    sys.stderr of the moment (callers and pytest swap it; a stream held
    from before may be closed)."""

    def __init__(self):
        super().__init__()
        self.setFormatter(logging.Formatter("drake %(levelname)s: "
                                            "%(message)s"))

    def emit(self, record):
        try:
            sys.stderr.write(self.format(record) + "\n")
            sys.stderr.flush()
        except Exception:  # noqa: BLE001  logging's own convention
            self.handleError(record)


_DROP_MESSAGES = _DropMessages()


def quiet_drake_logs():
    """Drops Drake's log lines that say nothing to a user; calling it twice
    is a no-op."""
    logging.getLogger("drake").addFilter(_DROP_MESSAGES)


def drake_log_level(verbose=False):
    """The level Drake's log is shown at: BALLBOT_DRAKE_LOG when set (and
    below --verbose's when both are), else VERBOSE_LEVEL with `verbose`,
    else DEFAULT_LEVEL."""
    text = os.environ.get(DRAKE_LOG_ENV, "").strip().lower()
    if text and text not in LEVELS:
        raise LogLevelError(
            f"ballbot: {DRAKE_LOG_ENV}={text!r}: allowed: "
            f"{', '.join(LEVELS)}")
    levels = [LEVELS[text]] if text else []
    if verbose:
        levels.append(VERBOSE_LEVEL)
    return min(levels) if levels else DEFAULT_LEVEL


def add_verbose_option(parser):
    """--verbose on an argparse (sub)parser: Drake's warnings and notes
    too (configure_drake_logs)."""
    parser.add_argument("--verbose", action="store_true",
                        help="show Drake's warnings and notes (also: "
                        f"{DRAKE_LOG_ENV}=warning|info|debug)")


def configure_drake_logs(verbose=False):
    """Shows Drake's log at drake_log_level(verbose) through this package's
    own handler (and not also through the root logger's), the quiet lines
    dropped.  Setting the level also sets spdlog's threshold (pydrake ties
    them), so hidden lines are not even formatted.  Calling it again
    changes the level only."""
    quiet_drake_logs()
    logger = logging.getLogger("drake")
    logger.setLevel(drake_log_level(verbose))
    if not any(isinstance(h, _DrakeHandler) for h in logger.handlers):
        logger.addHandler(_DrakeHandler())
    logger.propagate = False
