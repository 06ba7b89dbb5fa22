"""The ``gaitlab`` console script: ``gaitlab.cli.main``, with a SIGINT or SIGTERM that
arrives while the command is still starting up (importing numpy, pandas and Hydra) ending it
with the interrupted line and exit code 130 or 143, as everywhere else, not a traceback or
a silent end."""

from __future__ import annotations

import signal
import sys
from typing import Any

from gaitlab.errors import Interrupted, interrupted_message, is_sweep_command


def _interrupt(signum: int, frame: Any) -> None:
    raise Interrupted(signum)


def main() -> None:
    """Entry point of the ``gaitlab`` console script."""
    # SIGINT raises KeyboardInterrupt already; SIGTERM would end the process without a word.
    # One the command was started with ignored stays ignored (see gaitlab.cli.main).
    previous = signal.getsignal(signal.SIGTERM)
    if previous is not signal.SIG_IGN:
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        from gaitlab import cli
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        line = interrupted_message(sweep=is_sweep_command(sys.argv[1:]))
        print(f"gaitlab: {line}", file=sys.stderr, flush=True)
        raise SystemExit(128 + signum) from None
    cli.main()  # (which installs its own handlers, in place of this one)
