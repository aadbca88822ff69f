"""The atlas loop: every missing grid point computed on an executor, stored as its batch completes.

:func:`run_atlas` joins the grid (:mod:`.spec`), the store (:mod:`.store`) and an executor
(:mod:`fraccrash.executor`), and reports a :class:`~fraccrash.progress.Progress` (rate, time remaining)
through a callback. The library prints nothing.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..executor import ExecutorHandle, InProcessExecutor, make_executor
from ..progress import Progress, ProgressCallback
from .spec import AtlasSpec, evaluate_batch
from .store import AtlasStore, AtlasTable


def default_batch_size(pending: int, slots: int) -> int:
    """Points per task: at most 128, and about 16 tasks per slot (load balance, progress, little lost on a kill).

    A two-rod run at dt = 1e-4 takes ~1 ms, so 128 points make ~0.1 s of work per task: a Dask task's
    ~1-3 ms of overhead stays near 2 %, and a kill loses at most 2 batches per slot.
    """
    return max(1, min(128, math.ceil(pending / (16 * max(1, slots)))))

# -- the loop -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AtlasRun:
    """What :func:`run_atlas` returns."""

    table: AtlasTable
    """Every row, in grid index order (the content of atlas.csv)."""
    resumed: int
    """Points that were already on disk when the run started."""
    computed: int
    """Points this run computed."""
    elapsed: float
    """Seconds spent computing."""


def run_atlas(spec: AtlasSpec, out: str | Path, *, executor: ExecutorHandle | None = None,
              batch_size: int | None = None, progress: ProgressCallback | None = None) -> AtlasRun:
    """Compute every grid point missing from ``out`` and write ``out/atlas.csv``.

    Rows reach ``out/partial.csv`` as their batch completes (in any order); ``atlas.csv`` is written at
    the end in grid index order. An existing ``out`` made with other arguments is an :class:`InputError`.
    ``executor`` defaults to in-process (it is not closed here: the caller owns it).

    Parameters
    ----------
    spec
        The grid and the run settings (:func:`~fraccrash.atlas.make_spec`).
    out
        The atlas's directory (new, empty, or an earlier run of the same spec to resume).
    executor
        Where batches run (:func:`fraccrash.executor.make_executor`); None: in this process.
    batch_size
        Grid points per task; None: :func:`default_batch_size`.
    progress
        Called with a :class:`~fraccrash.progress.Progress` after every batch.

    Returns
    -------
    AtlasRun
        The table (the content of ``atlas.csv``) and what this run computed.
    """
    if batch_size is not None and (isinstance(batch_size, bool) or not isinstance(batch_size, int)
                                   or batch_size < 1):
        raise InputError("batch_size", f"must be a whole number >= 1, got {batch_size!r}")
    handle = executor or make_executor()
    store = AtlasStore(out, spec)
    store.open()
    try:
        todo = store.missing()
        resumed = store.done
        size = batch_size or default_batch_size(len(todo), handle.slots)
        batches = iter([todo[k:k + size] for k in range(0, len(todo), size)])
        window = max(1, 2 * handle.slots) if not isinstance(handle.executor, InProcessExecutor) else 1
        t0 = time.perf_counter()
        computed = 0
        warm: tuple[int, float] = (0, 0.0)

        def report() -> None:
            if progress is not None:
                progress(Progress(store.done, spec.size, time.perf_counter() - t0, resumed=resumed, warm_done=warm[0],
                                  warm_elapsed=warm[1]))

        report()
        inflight: set[cf.Future] = set()
        try:
            while True:
                while len(inflight) < window:
                    batch = next(batches, None)
                    if batch is None:
                        break
                    inflight.add(handle.executor.submit(evaluate_batch, spec, batch))
                if not inflight:
                    break
                finished, inflight = cf.wait(inflight, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    rows = fut.result()
                    store.append(rows)
                    computed += len(rows)
                if warm == (0, 0.0):
                    warm = (computed, time.perf_counter() - t0)
                report()
        except BaseException:
            for fut in inflight:
                fut.cancel()
            raise
        elapsed = time.perf_counter() - t0
        table = store.finish()
    finally:
        store.close()
    return AtlasRun(table=table, resumed=resumed, computed=computed, elapsed=elapsed)
