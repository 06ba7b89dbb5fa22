"""joblib's loky workers for gaitlab's sweeps, stopping with their sweep.

The sweeper hands a sweep's jobs to joblib with :class:`SweepBackend`, joblib's loky backend
with these differences:

* each worker runs :func:`init_worker` before its first job. SIGINT and SIGTERM are blocked
  from the moment the worker is forked (:meth:`SweepBackend.submit`), so that one arriving
  while the worker starts up waits for the handler installed there: a signal interrupts the
  job in progress (:class:`gaitlab.errors.Interrupted` inside it, so its guard removes its
  files and leaves its ``failed/`` record, see ``gaitlab.cli.run_guarded``) and marks the
  worker stopped, which then refuses the jobs still queued for it; outside a job it only
  marks the worker stopped. No KeyboardInterrupt ever reaches loky's code in a worker.
* a thread of each worker watches the process that started it; when that process is gone
  (SIGKILL of the sweep) it interrupts the job in progress as above and ends the worker.
* :meth:`SweepBackend.abort_everything`, which joblib calls when the sweep is interrupted,
  a job raises or the results are closed early, first sends SIGTERM to every worker and
  waits (at most :data:`STOP_GRACE_S`) until every job handed to the workers has come back,
  the ones in progress through their guard and the queued ones refused, and only then has
  loky kill the workers. A worker that ends on its own would make loky kill all the others
  at once (a "broken" pool), so the workers stay alive until then.

The graceful stop reads two attributes of loky's executor (``_processes``,
``_pending_work_items``); without them it falls back to loky's own abort.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

from joblib.parallel import LokyBackend

from gaitlab.errors import Interrupted

#: The signals that stop a sweep.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: How long an abort waits for the workers' jobs in progress to clean up (s).
STOP_GRACE_S = 10.0
#: How often a worker checks that the process that started it is alive (s).
PARENT_POLL_S = 0.2

# The state of this process as a worker (unused in the sweep's own process).
_parent: int | None = None  # the pid of the sweep's process, once init_worker ran
_running = False  # a job is in progress
_stop = 0  # the signal that stopped this worker (0: none)
_parent_gone = False


def init_worker(parent: int) -> None:
    """The initializer of a sweep's worker, started by the process ``parent``."""
    global _parent
    _parent = parent
    for signum in STOP_SIGNALS:
        # SIGTERM is the sweep's own way to stop its workers (stop_jobs); a SIGINT that the
        # sweep ignores (see gaitlab.cli.main), and its workers with it, stays ignored.
        if signum == signal.SIGTERM or signal.getsignal(signum) is not signal.SIG_IGN:
            signal.signal(signum, _on_signal)
    # Started while the signals are still blocked: the thread keeps them blocked, so they
    # go to the main thread, the one running the jobs.
    threading.Thread(
        target=_watch_parent, args=(parent,), name="gaitlab-parent", daemon=True
    ).start()
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def in_worker() -> bool:
    """Whether this process is a sweep's worker (joblib may run the jobs in the sweep's own
    process instead, with ``n_jobs=1``)."""
    return _parent is not None


def stopped() -> int:
    """The signal that stopped this worker (0: not stopped)."""
    return _stop


def _on_signal(signum: int, frame: Any) -> None:
    global _stop
    if _stop:  # the first signal is being handled: let the job's guard finish
        return
    _stop = signum
    if _running:
        raise Interrupted(signum)


@contextlib.contextmanager
def job_running() -> Iterator[None]:
    """The body is a job in progress: a stop signal raises Interrupted inside it (also one
    that came just before)."""
    global _running
    _running = True
    try:
        if _stop:
            raise Interrupted(_stop)
        yield
    finally:
        _running = False


def exit_if_orphaned() -> None:
    """End this worker now if the sweep's process is gone (after its job has settled)."""
    if _parent_gone:
        _exit()


def _exit() -> None:
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(1)


def _watch_parent(parent: int) -> None:
    """End this worker once ``parent`` is gone, after interrupting its job if one runs."""
    global _parent_gone
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    _parent_gone = True
    if not _running:
        _exit()
    os.kill(os.getpid(), signal.SIGTERM)  # its guard cleans up, then the job ends the worker
    deadline = time.monotonic() + STOP_GRACE_S
    while _running and time.monotonic() < deadline:
        time.sleep(0.05)
    _exit()


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM blocked in this thread (and the processes it forks) meanwhile."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def stop_jobs(executor: Any, grace: float = STOP_GRACE_S) -> None:
    """Stop the jobs handed to the loky ``executor``'s workers and wait until each has come
    back (at most ``grace`` seconds); the workers stay alive."""
    processes = getattr(executor, "_processes", None)
    items = getattr(executor, "_pending_work_items", None)
    if not isinstance(processes, dict) or not isinstance(items, dict):
        return
    futures = [item.future for item in list(items.values())]
    for process in list(processes.values()):
        if process.exitcode is None:
            with contextlib.suppress(OSError):
                os.kill(process.pid, signal.SIGTERM)
    concurrent.futures.wait(futures, timeout=grace)


class SweepBackend(LokyBackend):
    """joblib's loky backend whose workers stop with the sweep (see the module)."""

    def configure(
        self,
        n_jobs: int = 1,
        parallel: Any = None,
        prefer: str | None = None,
        require: str | None = None,
        idle_worker_timeout: float | None = None,
        **executor_args: Any,
    ) -> int:
        """As loky's, with :func:`init_worker` as the workers' initializer (and the signals
        blocked meanwhile, should the executor start its threads or workers here)."""
        executor_args.update(initializer=init_worker, initargs=(os.getpid(),))
        with _signals_blocked():
            return super().configure(
                n_jobs, parallel, prefer, require, idle_worker_timeout, **executor_args
            )

    def submit(self, func: Callable[..., Any], callback: Callable[..., Any] | None = None) -> Any:
        """As loky's, the workers it starts forked with SIGINT and SIGTERM blocked."""
        with _signals_blocked():
            return super().submit(func, callback)

    def abort_everything(self, ensure_ready: bool = True) -> None:
        """The jobs in progress stopped through their guards, then loky's abort."""
        if self._workers is not None:
            stop_jobs(self._workers)
        super().abort_everything(ensure_ready=ensure_ready)
