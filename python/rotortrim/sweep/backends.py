"""Where the cases run: in this process, on a local process pool, or on a Dask cluster. Each
backend has ``submit(run, *case) -> future`` (``run(*case)``: the source's case function, e.g.
:func:`rotortrim.sweep.tasks.run_case`), ``wait_first(futures) -> done set``, ``close()``,
``threads`` (the Jacobian threads each case sets, None: leave them) and ``workers``."""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

BACKENDS = ("local", "dask")


def cpu_count() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def _worker_init(parent_pid: int) -> None:
    """Worker processes ignore Ctrl-C (the driver handles it) and exit when the driver dies, e.g.
    by SIGKILL, instead of lingering as orphans."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(0)
            time.sleep(0.5)

    threading.Thread(target=watch, daemon=True, name="rotortrim-parent-watch").start()


class Serial:
    """In-process, one case at a time (workers=1): no pool, the Jacobian uses every core."""

    threads = None
    workers = 1

    def submit(self, run, *args):
        f: Future = Future()
        f.set_result(run(*args))
        return f

    @staticmethod
    def wait_first(pending):
        return set(pending)

    def close(self):
        pass


class LocalPool:
    """A ``spawn`` process pool of ``workers``; each case sets the Jacobian to cores // workers
    threads. A pool broken by a dead worker is replaced at the next submission."""

    def __init__(self, workers: int):
        self.workers = workers
        self.threads = max(1, (cpu_count() // workers))
        self._ctx = multiprocessing.get_context("spawn")
        self._new()

    def _new(self):
        self.ex = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                      initializer=_worker_init, initargs=(os.getpid(),))

    def submit(self, run, *args):
        try:
            return self.ex.submit(run, *args)
        except BrokenProcessPool:
            self.ex.shutdown(wait=False, cancel_futures=True)
            self._new()
            return self.ex.submit(run, *args)

    @staticmethod
    def wait_first(pending):
        return wait(pending, return_when=FIRST_COMPLETED).done

    def close(self):
        self.ex.shutdown(wait=True, cancel_futures=True)


class Dask:
    """A ``dask.distributed`` client on ``scheduler``, or on a LocalCluster of ``workers``
    single-threaded processes that it starts and closes."""

    def __init__(self, scheduler, workers):
        # dask.distributed is an optional extra (rotortrim[dask]) and slow to import: imported
        # only when this backend is chosen.
        try:
            from distributed import Client, LocalCluster
            from distributed import wait as dask_wait
        except ImportError as exc:  # pragma: no cover
            raise ImportError("the dask backend needs dask.distributed: "
                              "pip install 'rotortrim[dask]'") from exc
        self._wait = dask_wait
        self.cluster = None
        if scheduler:
            self.client = Client(scheduler)
            self.threads = None  # the cluster's workers keep their own thread settings
        else:
            # dashboard on a free port: distributed starts its HTTP server even with
            # dashboard_address=None, and a fixed 8787 collides with a second cluster
            self.cluster = LocalCluster(n_workers=workers or 2, threads_per_worker=1,
                                        processes=True, dashboard_address=":0",
                                        silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            self.threads = 1
        self.workers = len(self.client.scheduler_info().get("workers", {})) or (workers or 1)

    def submit(self, run, *args):
        return self.client.submit(run, *args, pure=False)

    def wait_first(self, pending):
        return set(self._wait(list(pending), return_when="FIRST_COMPLETED").done)

    def close(self):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


def pool_size(backend: str, workers: int | None, cases: int) -> int:
    """The worker processes of a local pool for ``cases`` cases (0: none, the cases run in this
    process or on Dask)."""
    if backend == "dask":
        return 0
    n = max(1, min(workers or cpu_count(), cases))
    return 0 if n == 1 else n


def make_backend(backend: str, scheduler, workers: int | None, cases: int):
    """The backend for ``backend`` ("local": Serial for one worker, else LocalPool; "dask")."""
    if backend == "dask":
        return Dask(scheduler, workers)
    n = pool_size(backend, workers, cases)
    return LocalPool(n) if n else Serial()
