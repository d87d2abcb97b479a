"""Drake's log lines that say nothing to a user of this package, dropped
(by the `ballbot` command and in every sweep worker)."""

import logging

QUIET_DRAKE_MESSAGES = (
    "Rigid (non-deformable) half spaces",  # no deformables here
    "Meshcat listening for connections",   # printed by us when it matters
)


class _DropMessages(logging.Filter):
    def filter(self, record):
        return not record.getMessage().startswith(QUIET_DRAKE_MESSAGES)


_DROP_MESSAGES = _DropMessages()


def quiet_drake_logs():
    """Drops Drake's log lines that say nothing to a user; calling it twice
    is a no-op."""
    logging.getLogger("drake").addFilter(_DROP_MESSAGES)
