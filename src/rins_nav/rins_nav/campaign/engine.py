"""Running a campaign: every run through :func:`rins_nav.core.offline.run_offline`, on Dask.

Engines (the results are the same bits on each):

* ``workers=0``: in this process, one run after the other (no Dask);
* ``workers=K`` (default 2): a local Dask cluster of ``K`` worker processes (one thread
  each) listening on 127.0.0.1, started and stopped here (nothing outlives the call);
* ``scheduler="tcp://HOST:PORT"``: the same tasks sent to a running Dask cluster, whose
  workers must see the output directory and import ``rins_nav``.

A task is a batch of runs: for each run ``i`` it runs every cell (the same unit and noise)
and writes them into the store (:func:`rins_nav.campaign.store.write_run`), so the client
only receives run counts and timings, never the ensemble. Then one task per cell computes
its statistics from the store.
"""

from __future__ import annotations

import math
import re
import socket
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rins_nav.campaign import store, theory
from rins_nav.campaign.plan import CampaignPlan, Cell
from rins_nav.core.kalman import nees
from rins_nav.core.mechanization import TableMemo
from rins_nav.core.offline import run_offline
from rins_sim.errors import ConfigError
from rins_sim.world.simulate import truth_key

ProgressFn = Callable[[int, int, str], None]
"""``(done, total, what)``, e.g. :meth:`rins_nav.verbs.progress.Progress.update`."""

SCHEDULER_RE = re.compile(r"^tcp://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9.\-]+):(\d{1,5})$")
CONNECT_TIMEOUT_S = 10.0
"""How long to try to reach a ``--scheduler`` before giving up."""


TRUTH_MEMO_MAX_SAMPLES = 2_000_000
"""Longest run whose error-free samples a worker keeps for the next runs of its cell."""

TABLE_MEMO_MAX_SAMPLES = 500_000
"""Longest run whose table demodulation a worker keeps (168 bytes a sample, 84 MB)."""

MEMO_CELLS = 8
"""Cells whose memos a worker keeps (a task runs every cell of a run, then the next run)."""

RUN_CHUNK_SAMPLES = 250_000
"""IMU samples a campaign run pushes through the stream at a time.

A 600 s run at 200 Hz goes in one piece instead of six of the default
(:data:`rins_nav.core.offline.CHUNK`): the stream's Python per chunk is paid once, 7-8 % of
a run; the result does not depend on it. Longer runs go in pieces of this size (a few tens
of MB of arrays in a worker).
"""

_CELL_MEMOS: dict[str, tuple[dict[tuple[int, int], tuple[np.ndarray, np.ndarray]],
                             TableMemo]] = {}
"""This process's memos by :func:`rins_sim.world.simulate.truth_key`."""


def _cell_memos(sc: Any) -> tuple[dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] | None,
                                  TableMemo | None]:
    """The memos shared by the runs of a cell in this process: error-free samples, table.

    Each is ``None`` for a run too long to keep.
    """
    n = sc.n_imu_samples
    if n > TRUTH_MEMO_MAX_SAMPLES:
        return None, None
    key = truth_key(sc)
    if key not in _CELL_MEMOS and len(_CELL_MEMOS) >= MEMO_CELLS:
        _CELL_MEMOS.pop(next(iter(_CELL_MEMOS)))
    truth, table = _CELL_MEMOS.setdefault(key, ({}, TableMemo(TABLE_MEMO_MAX_SAMPLES)))
    return truth, (table if n <= TABLE_MEMO_MAX_SAMPLES else None)


def run_errors(cell: Cell, run: int) -> np.ndarray:
    """Channels of run ``run`` of one cell at the output stamps, shape (T, 10).

    The errors (rad, m/s, m) and ``nees_nav`` (:data:`rins_nav.campaign.plan.CHANNELS`).
    One thread per worker (``threads=1``: the workers have the cores); the cell's
    error-free samples and its table's part of the increments are computed by its first run
    in this process and reused (:func:`_cell_memos`; the same bits); the samples go through
    the stream :data:`RUN_CHUNK_SAMPLES` at a time.
    """
    sc = cell.run_scenario(run)
    truth_memo, table_memo = _cell_memos(sc)
    res = run_offline(sc, open_loop=False, threads=1, chunk=RUN_CHUNK_SAMPLES,
                      truth_memo=truth_memo, table_memo=table_memo)
    e = res.errors
    err = np.concatenate([e.attitude_rad, e.velocity_mps, e.position_m], axis=1)
    return np.concatenate([err, nees_nav(err, res.filter_cov, sc)[:, None]], axis=1)


def nav_states(sc: Any) -> list[int]:
    """Indices of the navigation states the filter estimates (of the 9 errors).

    ``nav.vertical_channel: fixed`` holds the down velocity and height: those two states
    are left out (7 degrees of freedom, else 9).
    """
    return [0, 1, 2, 3, 4, 6, 7] if sc.nav.vertical_channel == "fixed" else list(range(9))


def nees_nav(err: np.ndarray, cov: np.ndarray | None, sc: Any) -> np.ndarray:
    """NEES per degree of freedom of the navigation states (:func:`nav_states`).

    NaN at every stamp without a filter.
    """
    if cov is None:
        return np.full(err.shape[0], np.nan)
    keep = nav_states(sc)
    sub = cov[:, keep][:, :, keep]
    return nees(err[:, keep], sub) / len(keep)


def run_batch(path: str, cells: Sequence[Cell], runs: Sequence[int]) -> dict[str, Any]:
    """Run and store the runs ``runs`` of every cell (the task a worker executes).

    Returns
    -------
    dict
        ``runs`` (how many) and ``seconds`` (compute time in the task).
    """
    t0 = time.perf_counter()
    for i in runs:
        errs = np.stack([run_errors(c, int(i)) for c in cells])
        store.write_run(Path(path), int(i), errs)
    return {"runs": len(runs), "seconds": time.perf_counter() - t0}


def check_scheduler(address: str) -> str:
    """Check the form ``tcp://HOST:PORT`` of a scheduler address.

    Raises
    ------
    ConfigError
        Naming the address and the form expected.
    """
    m = SCHEDULER_RE.match(address)
    if m is None or not 0 < int(m.group(2)) < 65536:
        raise ConfigError(f"--scheduler {address!r}: expected tcp://HOST:PORT (e.g. "
                          "tcp://127.0.0.1:8786)")
    return address


def batches(runs: Sequence[int], workers: int, size: int | None = None) -> list[list[int]]:
    """Split the runs into tasks: about 8 per worker, at most 4 runs each (progress)."""
    runs = list(runs)
    if not runs:
        return []
    if size is None:
        size = max(1, min(4, math.ceil(len(runs) / (8 * max(1, workers)))))
    return [runs[i:i + size] for i in range(0, len(runs), size)]


WORKER_ENVIRON = {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1}
"""Environment of the local cluster's worker processes (Dask's ``pre-spawn-environ``).

Dask's default also sets ``MALLOC_TRIM_THRESHOLD_=65536``; an explicit trim threshold turns
off glibc's adaptive mmap threshold, so every large array of a run is mapped and faulted in
afresh, and a campaign run took 0.18 s instead of 0.10 s (``bench_campaign.py``).
"""

WORKER_CONFIG = {"distributed.worker.daemon": True,
                 "distributed.scheduler.work-stealing": True,
                 "distributed.worker.profile.enabled": False,
                 "distributed.nanny.pre-spawn-environ": WORKER_ENVIRON}
"""Dask configuration of the local cluster.

The workers' statistical profiler is off: every 10 ms it walks the stack of the thread that
runs a task, which held the GIL often enough to make a run 18 % slower in a worker (0.126 s
against 0.107 s with it off, one worker, the campaign scenario).
"""


def _local_cluster(workers: int) -> Any:
    import dask
    from distributed import LocalCluster

    dask.config.set({k: dict(v) if isinstance(v, dict) else v
                     for k, v in WORKER_CONFIG.items()})
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                        host="127.0.0.1", dashboard_address=None, silence_logs=50,
                        scheduler_port=0)


def _connect(address: str) -> Any:
    from distributed import Client

    m = SCHEDULER_RE.match(address)
    assert m is not None
    host, port = m.group(1).strip("[]"), int(m.group(2))
    try:  # a plain TCP probe first: a refused or unroutable address fails at once
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S).close()
        return Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"--scheduler {address}: cannot connect to a Dask scheduler "
                          f"there ({type(exc).__name__}: {exc})") from None


WARM_DURATION_S = 1.0
"""Length of the short run of each cell a worker makes while the store is being created."""


def warm_worker(cells: Sequence[Cell]) -> int:
    """Load what the runs need in this worker: the modules and every kernel signature.

    One :data:`WARM_DURATION_S` run of each cell, outside the cells' memos and with its own
    seeds, so the first real run of a worker does not pay the numba cache loads (about
    0.5 s). Returns how many cells were warmed (a cell whose short version a rule refuses
    is skipped: its real runs report their own errors).
    """
    warmed = 0
    for c in cells:
        try:
            sc = c.run_scenario(0).with_overrides([f"shared.duration_s={WARM_DURATION_S!r}"])
        except ConfigError:
            continue
        run_offline(sc, open_loop=False, threads=1)
        warmed += 1
    return warmed


class EngineStart:
    """The engine of a campaign, started in a background thread.

    A local cluster takes about a second to start and each of its workers another second to
    import rins and load its kernels (:func:`warm_worker`); ``rins campaign`` starts it
    before it creates the store, so both happen at once. :meth:`client` waits for the start
    and raises what it raised (a :class:`~rins_sim.errors.ConfigError` for a scheduler that
    cannot be reached); :meth:`close` stops what was started, after the start has finished,
    so nothing outlives it (:meth:`start_close` lets it stop while the caller goes on).

    Parameters
    ----------
    workers : int
        Worker processes of the local cluster (ignored with ``scheduler``), 1 or more.
    scheduler : str, optional
        Address of a running Dask scheduler (:func:`check_scheduler`'s form).
    cells : sequence of Cell
        The cells the workers are warmed for (none: no warm-up).
    """

    def __init__(self, workers: int, scheduler: str | None = None,
                 cells: Sequence[Cell] = ()) -> None:
        if scheduler is not None:
            check_scheduler(scheduler)
        self._workers = workers
        self._scheduler = scheduler
        self._cells = list(cells)
        self._cluster: Any = None
        self._client: Any = None
        self._error: BaseException | None = None
        self._closer: threading.Thread | None = None
        self._close_error: BaseException | None = None
        self._thread = threading.Thread(target=self._start, name="rins-campaign-engine",
                                        daemon=True)
        self._thread.start()

    def _start(self) -> None:
        try:
            if self._scheduler is not None:
                self._client = _connect(self._scheduler)
            else:
                from distributed import Client

                self._cluster = _local_cluster(self._workers)
                self._client = Client(self._cluster)
            if self._cells:
                self._client.run(warm_worker, self._cells)
        except BaseException as exc:  # handed to the caller of client()
            self._error = exc

    @property
    def engine(self) -> str:
        """``tcp`` (a running scheduler) or ``local-cluster``."""
        return "tcp" if self._scheduler is not None else "local-cluster"

    def client(self) -> Any:
        """The connected ``distributed.Client``, once the start is done."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._client

    def start_close(self) -> None:
        """Begin :meth:`close` in a background thread (e.g. while the figures are drawn).

        :meth:`close` then waits for it and raises what it raised.
        """
        if self._closer is None:
            self._closer = threading.Thread(target=self._close_in_thread,
                                            name="rins-campaign-engine-close", daemon=True)
            self._closer.start()

    def _close_in_thread(self) -> None:
        try:
            self._close_now()
        except BaseException as exc:  # handed to the caller of close()
            self._close_error = exc

    def close(self) -> None:
        """Close the client and the local cluster (after the start has finished)."""
        if self._closer is None:
            self._close_now()
            return
        self._closer.join()
        if self._close_error is not None:
            err, self._close_error = self._close_error, None
            raise err

    def _close_now(self) -> None:
        self._thread.join()
        try:
            if self._client is not None:
                self._client.close()
        finally:
            if self._cluster is not None:
                self._cluster.close()
            self._client = self._cluster = None


def execute(plan: CampaignPlan, path: Path, todo: Sequence[int], *, workers: int = 2,
            scheduler: str | None = None, progress: ProgressFn | None = None,
            batch_size: int | None = None,
            started: EngineStart | None = None) -> dict[str, Any]:
    """Compute the runs ``todo`` into the store, then every cell's statistics.

    Parameters
    ----------
    plan : CampaignPlan
    path : Path
        The store (:func:`rins_nav.campaign.store.create` made it).
    todo : sequence of int
        Run indices still to compute.
    workers : int
        0: in this process; K: a local cluster of K processes (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a running Dask scheduler.
    progress : callable, optional
        ``progress(done, total, what)`` as runs complete (``total`` = all runs).
    batch_size : int, optional
        Runs per task (default: :func:`batches`).
    started : EngineStart, optional
        An engine started earlier (the caller closes it); without it the engine of
        ``workers`` and ``scheduler`` is started here and closed before returning.

    Returns
    -------
    dict
        ``engine``, ``workers``, ``runs_s`` (wall time of the runs), ``stats_s``, ``final``
        (per cell: the final-stamp row of :func:`rins_nav.campaign.store.cell_statistics`),
        ``task_seconds`` (summed compute time of the run tasks), ``theory_rad`` (per cell,
        :func:`rins_nav.campaign.theory.closed_form_curves` at the output stamps).
    """
    path = Path(path).resolve()  # workers of a remote cluster may have another cwd
    cells = list(plan.cells)
    total = plan.runs
    already = total - len(todo)
    t0 = time.perf_counter()
    task_s = 0.0
    if progress is not None:
        progress(already, total, "")
    if scheduler is None and workers == 0:
        done = already
        for part in batches(todo, 1, batch_size or 1):
            r = run_batch(str(path), cells, part)
            done += r["runs"]
            task_s += r["seconds"]
            if progress is not None:
                progress(done, total, f"run {part[-1]}")
        t1 = time.perf_counter()
        final = [store.cell_statistics(path, c) for c in range(len(cells))]
        curves = theory.closed_form_curves([c.scenario for c in cells], plan.t_rel_s)
        return {"engine": "in-process", "workers": 0, "runs_s": t1 - t0,
                "stats_s": time.perf_counter() - t1, "final": final, "task_seconds": task_s,
                "theory_rad": curves}
    own = started is None
    eng = EngineStart(workers, scheduler) if started is None else started
    try:
        client = eng.client()
        from distributed import as_completed

        n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
        parts = batches(todo, n_workers, batch_size)
        futures = [client.submit(run_batch, str(path), cells, p, pure=False) for p in parts]
        done = already
        try:
            for fut in as_completed(futures):
                r = fut.result()
                done += r["runs"]
                task_s += r["seconds"]
                if progress is not None:
                    progress(done, total, "")
            t1 = time.perf_counter()
            stats = [client.submit(store.cell_statistics, path, c, pure=False)
                     for c in range(len(cells))]
            # the closed forms too: a worker has the kernels the truth needs loaded
            curves_f = client.submit(theory.closed_form_curves, [c.scenario for c in cells],
                                     plan.t_rel_s, pure=False)
            final = client.gather(stats)
            curves = curves_f.result()
        except BaseException:
            client.cancel(futures)
            raise
        return {"engine": eng.engine, "workers": n_workers, "runs_s": t1 - t0,
                "stats_s": time.perf_counter() - t1, "final": final, "task_seconds": task_s,
                "theory_rad": curves}
    finally:
        if own:
            eng.close()
