"""The error a user's input or environment causes, at every layer of gaitlab."""

from __future__ import annotations


class UserError(ValueError):
    """Bad input from the user: reported as one line, with a non-zero exit."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM ended the run; ``done`` of ``total`` jobs were complete by then."""

    def __init__(self, signum: int, done: int | None = None, total: int | None = None) -> None:
        super().__init__(signum)
        self.signum = signum
        self.done = done
        self.total = total


class SweepIncomplete(Exception):
    """Some jobs of a sweep failed or were not run; the message says how many and why."""

    def __init__(self, message: str, bad_input: bool) -> None:
        super().__init__(message)
        self.bad_input = bad_input
