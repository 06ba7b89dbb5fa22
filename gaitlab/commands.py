"""``python -m gaitlab.commands``: several ``gaitlab`` commands, one after the other, in one
process, so that the interpreter, Hydra and gaitlab are imported once rather than once a
command (``task=report`` runs its parts so).

Each line on stdin is a command's arguments as a JSON list; each command runs as
``gaitlab ARGS`` would in the working directory (``gaitlab.cli.run_captured``), and one JSON
line goes back for it, ``{"code": <exit code>, "stderr": <the end of its stderr>}``. The
replies have the process's stdout to themselves: whatever else writes to file descriptor 1
goes to stderr. End of input ends the process.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import IO

from gaitlab.cli import run_captured

#: How much of a command's stderr a reply carries (its one-line error is at the end).
STDERR_TAIL = 2000


def serve(commands: IO[str], replies: IO[str]) -> None:
    """Run every command read from ``commands``, replying to each on ``replies``."""
    for line in commands:
        code, _, err = run_captured(Path.cwd(), json.loads(line))
        replies.write(json.dumps({"code": code, "stderr": err[-STDERR_TAIL:]}) + "\n")
        replies.flush()


def main() -> None:
    """Serve stdin, replying on the process's stdout (stray output goes to stderr)."""
    replies = os.fdopen(os.dup(sys.stdout.fileno()), "w")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    serve(sys.stdin, replies)


if __name__ == "__main__":
    main()
