"""Child Python processes that never import from the directory they were started in.

A Python process started with ``-m`` or ``-c`` puts its working directory first on
``sys.path``: a ``yaml.py`` or ``joblib/`` in the directory where a user runs gaitlab (a
shared sweep, a colleague's checkout) would be imported, and run, in place of the library.
gaitlab's own children are started so (task=report's ``python -m gaitlab.commands``, the
joblib launcher's workers and loky's resource tracker, and the processes other launchers
start for a sweep's jobs, such as submitit's), so they are started with Python's
safe-path mode (``PYTHONSAFEPATH``, Python 3.11 and later), which leaves the working
directory off ``sys.path``. The ``gaitlab`` command itself is a script in the environment's
``bin/``, whose directory, not the working directory, heads its path.

It imports nothing of gaitlab's, so any layer may use it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

#: The variable that starts Python in safe-path mode, and its value.
SAFE_PATH = ("PYTHONSAFEPATH", "1")


def child_environment() -> dict[str, str]:
    """This process's environment for a child Python process: in safe-path mode (a value
    the user set is kept)."""
    name, value = SAFE_PATH
    return {name: value, **os.environ}


@contextlib.contextmanager
def safe_path_children() -> Iterator[None]:
    """Child Python processes started meanwhile (by a library that starts them from this
    process's environment, as loky does) start in safe-path mode; the environment is as it
    was afterwards."""
    name, value = SAFE_PATH
    if name in os.environ:
        yield
        return
    os.environ[name] = value
    try:
        yield
    finally:
        os.environ.pop(name, None)
