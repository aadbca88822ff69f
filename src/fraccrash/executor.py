"""Where independent tasks run: in this process, on a local process pool, or on a Dask cluster.

Anything with the :class:`concurrent.futures.Executor` interface will do; :func:`make_executor` builds
the three the command line offers: :class:`InProcessExecutor`, a local process pool, and a Dask
distributed cluster (through ``Client.get_executor``). The atlas and the paper's reproduction both run
their work here.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import re
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .errors import InputError


class InProcessExecutor(cf.Executor):
    """A :class:`concurrent.futures.Executor` that runs each task at submission, in this process."""

    def submit(self, fn, /, *args, **kwargs) -> cf.Future:
        """Run ``fn(*args, **kwargs)`` now; return a completed future."""
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except Exception as exc:  # KeyboardInterrupt is left to propagate
            fut.set_exception(exc)
        return fut


@dataclass
class ExecutorHandle:
    """An executor and what the sweep loop needs to know about it."""

    executor: cf.Executor
    """Where batches run."""
    slots: int
    """How many batches it runs at once (workers x threads)."""
    description: str
    """One line for the user, e.g. ``process pool, 2 workers``."""
    _close: Callable[[], None] = field(default=lambda: None, repr=False)
    """Releases what the executor holds (a pool's processes, a Dask client)."""

    def close(self) -> None:
        """Release the executor (and the Dask client, if any)."""
        self._close()

    def __enter__(self) -> ExecutorHandle:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def make_executor(workers: int | None = None, scheduler: str | None = None,
                  connect_timeout: float = 10.0) -> ExecutorHandle:
    """In-process (default), a local process pool (``workers``) or a Dask cluster (``scheduler``).

    Process-pool workers are started with ``spawn``: forking a process that runs threads (a Dask client,
    a test harness) can deadlock, and each worker loads the numba cache once anyway. A Dask cluster's
    workers need fraccrash installed; each runs a batch per thread.

    Parameters
    ----------
    workers
        Local worker processes (>= 1); None: none.
    scheduler
        A Dask scheduler address ``[tcp://]HOST:PORT``; None: none.
    connect_timeout
        Seconds to wait for the Dask scheduler.

    Returns
    -------
    ExecutorHandle
        The executor and its number of slots; close it (or use it as a context manager).
    """
    if workers is not None and scheduler is not None:
        raise InputError("workers", "give `workers` (local processes) or `scheduler` (Dask), not both")
    if scheduler is not None:
        check_scheduler_address(scheduler, probe_timeout=min(connect_timeout, 3.0))
        try:
            from distributed import Client
        except ImportError:
            raise InputError("scheduler", "needs Dask: pip install 'fraccrash[dask]'") from None
        try:
            client = Client(scheduler, timeout=connect_timeout, set_as_default=False)
        except Exception as exc:  # unreachable, not an address, or tls:// without its security settings
            reason = " ".join(str(exc).split()) or exc.__class__.__name__
            raise InputError("scheduler", f"cannot connect to a Dask scheduler at {scheduler}: {reason}") from None
        slots = sum(client.nthreads().values())  # threads per worker, summed
        if slots == 0:
            # a scheduler without workers accepts the tasks and never runs them: the run waited for good
            client.close()
            raise InputError("scheduler", f"the Dask scheduler at {scheduler} has no workers: start one "
                                          f"(`dask worker {scheduler}`) before the run")
        executor = client.get_executor(pure=False)

        def close() -> None:
            executor.shutdown(wait=False)
            client.close()

        return ExecutorHandle(executor, max(1, slots), f"Dask cluster at {scheduler}, {slots} threads", close)
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise InputError("workers", f"must be a whole number >= 1, got {workers!r}")
        import multiprocessing

        pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                      initializer=_exit_with_parent, initargs=(os.getpid(),))

        def close_pool() -> None:
            pool.shutdown(wait=True, cancel_futures=True)

        return ExecutorHandle(pool, workers, f"process pool, {workers} workers", close_pool)
    return ExecutorHandle(InProcessExecutor(), 1, "in-process")


_SCHEDULER_RE = re.compile(r"^(?:(tcp|tls|ws|wss)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


def check_scheduler_address(address: str, probe_timeout: float | None = 3.0) -> None:
    """Raise :class:`InputError` at once unless ``address`` is a Dask scheduler address that answers.

    The form is ``[tcp|tls|ws|wss://]HOST:PORT``; with ``probe_timeout`` a TCP connection is tried first,
    so an address where nothing listens is refused in at most that many seconds rather than after the
    client's own retries.
    """
    m = _SCHEDULER_RE.match(address.strip()) if isinstance(address, str) else None
    if not m:
        raise InputError("scheduler", f"must be a Dask scheduler address [tcp://]HOST:PORT (e.g. "
                         f"tcp://127.0.0.1:8786), got {address!r}")
    host, port = m.group(2).strip("[]"), int(m.group(3))
    if not 0 < port < 65536:
        raise InputError("scheduler", f"port must be in 1..65535, got {port}")
    if probe_timeout is None:
        return
    import socket

    try:
        socket.create_connection((host, port), timeout=probe_timeout).close()
    except OSError as exc:
        reason = exc.strerror or exc.__class__.__name__
        raise InputError("scheduler", f"no Dask scheduler answers at {address} ({reason})") from None


def _exit_with_parent(parent: int) -> None:
    """Process-pool initializer: end this worker once its parent is gone.

    A pool worker blocks on its task queue forever if the parent is killed (kill -9 runs no clean-up), so
    without this each killed run would leave its idle workers behind.
    """
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="fraccrash-exit-with-parent", daemon=True).start()
