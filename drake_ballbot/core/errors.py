"""The error of a bad scenario, wherever it is found (the loader, a ball's
guards, the world's checks): its message is one line naming the file, the
key and what is allowed; the `ballbot` command prints it and exits with
status 2."""


class ScenarioError(ValueError):
    """Bad scenario input; the message is one line meant for the user."""
