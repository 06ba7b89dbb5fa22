"""Progress bars (tqdm) for long work, shown only on a terminal.

``bar`` is the one switch: it returns a ``tqdm`` bar when progress is wanted
(``progress=true``, the default) and standard output is a terminal, and None otherwise, in
which case callers print their plain progress lines as before (so logs and pipes get text,
not carriage returns); tqdm is imported only for a bar. ``Steps`` names the parts of a task
as they start (task=report, task=walk, task=mappers) the same way.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from tqdm import tqdm


def on_terminal(stream: Any = None) -> bool:
    """Whether ``stream`` (default: standard output) is a terminal."""
    stream = sys.stdout if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def bar(total: int, desc: str, enabled: bool, unit: str = "it") -> tqdm | None:
    """A tqdm bar of ``total`` units when ``enabled`` and standard output is a terminal,
    else None (the caller prints plain lines instead)."""
    if not (enabled and on_terminal()):
        return None
    from tqdm import tqdm  # (about 9 ms to import): only where a bar is drawn

    return tqdm(total=total, desc=desc, unit=unit, file=sys.stdout)


class Steps:
    """The named parts of a task as they start: one bar over them on a terminal, else one
    plain line ``<desc>: <name>`` per part (nothing when ``enabled`` is false)."""

    def __init__(self, total: int, desc: str, enabled: bool) -> None:
        self.desc = desc
        self.enabled = enabled
        self.bar = bar(total, desc, enabled, unit="step")
        self.started = 0

    def start(self, name: str) -> None:
        """Mark the previous part done and name the one starting now."""
        if self.bar is not None:
            if self.started:
                self.bar.update(1)
            self.bar.set_description(f"{self.desc}: {name}")
        elif self.enabled:
            print(f"{self.desc}: {name}", flush=True)
        self.started += 1

    def close(self) -> None:
        """Finish the bar (the last part is done)."""
        if self.bar is not None:
            if self.started:
                self.bar.update(1)
            self.bar.close()

    def __enter__(self) -> Steps:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
