"""Where a campaign's runs fly: a local pool of threads or processes, or any
:class:`concurrent.futures.Executor` (a Dask ``Client.get_executor()`` too), fed batches
of run ids with a bounded number in flight; the records are stored as they finish."""

from __future__ import annotations

import importlib
import sys
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from typing import Any, Protocol

from ..errors import ParameterError
from .run import Job, RunRecord, fly_batch

__all__ = ["fly_all", "local_pool", "progress_bar"]


class _Appends(Protocol):
    def append(self, rec: RunRecord) -> None: ...


def fly_all(store: _Appends, ex: Executor, job: Job, todo: list[int], workers: int, batch: int | None,
            progress: bool | None, name: str) -> None:  # fmt: skip
    """Fly the runs ``todo`` of ``job`` on ``ex`` in batches (``batch`` runs, default from
    the number of runs and ``workers``), appending each record to ``store`` as its batch
    finishes; ``progress``: a bar named ``name`` on stderr (None: when it is a terminal)."""
    size = batch or max(1, min(64, len(todo) // (8 * max(1, workers)) or 1))
    chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
    in_flight_max = max(4, 4 * max(1, workers))
    bar = progress_bar(len(todo), name, progress)
    failed = 0
    pending: set[Future[list[RunRecord]]] = set()
    it = iter(chunks)
    try:
        while True:
            while len(pending) < in_flight_max:
                chunk = next(it, None)
                if chunk is None:
                    break
                pending.add(ex.submit(fly_batch, job, chunk))
            if not pending:
                break
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                for rec in fut.result():
                    store.append(rec)
                    failed += rec.status != "ok"
                    if bar is not None:
                        bar.update(1)
                        bar.set_postfix(failed=failed, refresh=False)
    finally:
        for fut in pending:
            fut.cancel()
        if bar is not None:
            bar.close()


def local_pool(pool: str, workers: int) -> Executor:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError("workers", f"must be a whole number >= 1, got {workers!r}")
    if pool == "threads":
        from concurrent.futures import ThreadPoolExecutor

        return ThreadPoolExecutor(max_workers=workers, thread_name_prefix="uamgpr-campaign")
    if pool == "processes":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    raise ParameterError("pool", f"must be 'threads' or 'processes', got {pool!r}")


def progress_bar(total: int, name: str, enabled: bool | None) -> Any:
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    tqdm = importlib.import_module("tqdm").tqdm
    return tqdm(total=total, desc=name, unit="run", file=sys.stderr, dynamic_ncols=True)

