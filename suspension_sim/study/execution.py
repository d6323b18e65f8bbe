"""Where a study's runs execute: this process, an embedded Dask LocalCluster, or any Dask cluster.

A cluster is given by address. The only difference between them is the executor; chunks,
rows and files are the same, so moving a study to a cluster changes an address and nothing else.

The runs are generated as they are submitted (:meth:`.design.Study.iter_runs`), a window at a
time, and only a few tasks per worker are in flight, so a study of a million runs starts at once
and holds little in memory. On a Dask cluster Ctrl-C is taken by this process alone (the
LocalCluster's workers ignore it): the tasks in flight are cancelled, the cluster is shut down
and :class:`StudyInterrupted` says how many runs are saved. A lost scheduler stops the study
with :class:`StudyStopped`, saying the same.
"""
from __future__ import annotations

import itertools
import logging
import math
import os
import shutil
import signal
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence

import pandas as pd
from tqdm import tqdm

from suspension_common.errors import SuspensionError
from suspension_common.params import ParameterError, check_int, check_positive
from ..plant.batch import MAX_GROUP_RUNS
from ..plant.quarter_car import QuarterCarParams
from .design import RunSpec, Study
from .runs import STATUS_OK, batch_groups, batchable, failed_row, run_chunk
from .report import write_report
from .store import ResultStore
from .tuning import tune
from .vehicle import VehicleStudy, work_of

#: ``--scheduler`` values that are not an address.
LOCAL, IN_PROCESS = "local", "inprocess"
#: Simulated seconds of stepped runs per task: about a second of work, so the scheduler's
#: per-task cost (~1 ms) is negligible, yet a killed worker loses little.
STEPPED_CHUNK_SIM_S = 100.0
#: Tasks per worker at least, so the last tasks do not leave workers idle.
TASKS_PER_WORKER = 4
#: Fewest passive (batched) runs per batched task: two SIMD vectors of 4 lanes.
MIN_BATCH_RUNS = 8
#: Runs generated and planned into tasks at a time (a window of the study order).
WINDOW_RUNS = 4096
#: Tasks in flight per worker: one running, one queued, so no worker waits for this process.
IN_FLIGHT_PER_WORKER = 2
#: How often [s] a wait on the cluster looks for Ctrl-C and a lost scheduler.
POLL_S = 0.1
#: How often [s] the tasks in flight follow the cluster's worker count.
WORKER_COUNT_S = 5.0
#: Most runs the command line starts without ``--yes``: about 1 core-hour of 10 s batched closed-loop runs.
MAX_RUNS_UNCONFIRMED = 100_000
#: Core seconds per simulated second of each kind of run, from docs/benchmarks.md on this 2-core machine
#: (a batched passive 10 s quarter-car run with metrics and stress: about 0.02 s; a law in the closed-loop batch
#: 1.1-1.4x that; the FE corner's bare core at 47x real time, plus metrics): the basis of the estimate printed
#: at the start.
CORE_S_PER_SIM_S = {"batched": 0.002, "batched closed-loop": 0.003, "FE corner": 0.025,
                    # a vehicle run compiled, law inside, with metrics and the stress of four corners: vehicle_tradeoff
                    # (4280 simulated s) ran in about 80 s on 2 workers (docs/benchmarks.md, "Round 5")
                    "vehicle": 0.037}


class StudyStopped(SuspensionError):
    """A study that cannot go on (its scheduler was lost); the message says how many runs are saved."""


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C in a study, saying how many runs are saved (``saved`` of ``total`` in ``chunks``)."""

    def __init__(self, saved: int, total: int, chunks: Path):
        super().__init__(f"{saved} of {total} runs are saved in {chunks}")
        self.saved, self.total, self.chunks = saved, total, chunks


def dask_setup(worker) -> None:
    """Dask preload of the LocalCluster's workers: Ctrl-C is for this process, which then shuts them down.

    A terminal sends SIGINT to every process of its foreground group, workers included; each would
    print its own traceback.
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def _sigint_as_flag():
    """While open, the first Ctrl-C sets the yielded event instead of raising wherever the program is.

    A KeyboardInterrupt raised in a thread blocked in ``distributed.utils.sync`` reaches Dask's
    event loop half done (its ``cancel`` callback then fails with ``NameError: cannot access free
    variable 'future'``), and one raised while a chunk is written loses the count of saved runs;
    the executors look at the event between tasks and waits and stop cleanly instead. A second
    Ctrl-C raises at once. Off the main thread, where no signal arrives, the event never gets set.
    """
    flag = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def on_sigint(signum, frame):
        if flag.is_set():
            raise KeyboardInterrupt
        flag.set()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


class InProcessExecutor:
    """Runs every task here, one after the other (reference, debugging, tests).

    Parameters
    ----------
    interrupted : threading.Event, optional
        Set by Ctrl-C (:func:`open_executor`): no task starts after it, KeyboardInterrupt instead.
    """

    address = IN_PROCESS
    n_workers = 1

    def __init__(self, interrupted: threading.Event | None = None):
        self.interrupted = interrupted or threading.Event()

    def map_unordered(self, fn: Callable, items: Iterable) -> Iterator:
        """``fn(item)`` for every item, lazily (in order here; callers must not rely on the order).

        Parameters
        ----------
        fn : callable
            A picklable callable of one item (it may run in another process).
        items : iterable
            The items.

        Returns
        -------
        iterator
            The results, as they are done.

        Raises
        ------
        KeyboardInterrupt
            Before the next task once :attr:`interrupted` is set.
        """
        for item in items:
            if self.interrupted.is_set():
                raise KeyboardInterrupt
            yield fn(item)

    def map(self, fn: Callable, items: Iterable) -> list:
        """``fn(item)`` for every item, in order; arguments as :meth:`map_unordered`.

        Returns
        -------
        list
            The results, in the order of ``items``.
        """
        return list(self.map_unordered(fn, items))


class DaskExecutor:
    """Tasks on a Dask cluster through a ``distributed.Client``.

    Parameters
    ----------
    client : distributed.Client
        Connected client; the executor does not close it.
    address : str
        What to call the cluster in log lines.
    interrupted : threading.Event, optional
        Set by Ctrl-C (:func:`open_executor`); a wait that sees it cancels its tasks and raises KeyboardInterrupt.
    """

    def __init__(self, client, address: str, interrupted: threading.Event | None = None):
        self.client = client
        self.address = address
        self.interrupted = interrupted or threading.Event()

    @property
    def n_workers(self) -> int:
        """Workers the scheduler knows now (at least 1)."""
        return max(1, len(self.client.scheduler_info()["workers"]))

    def _check(self, futures) -> None:
        """Raise KeyboardInterrupt after Ctrl-C, :class:`StudyStopped` when the scheduler is lost."""
        if self.interrupted.is_set():
            raise KeyboardInterrupt
        if self.client.status not in ("running", "newly-created") or any(f.cancelled() for f in futures):
            for name in [n for n in logging.root.manager.loggerDict if n.split(".")[0] == "distributed"]:
                logging.getLogger(name).setLevel(logging.CRITICAL)   # the client's reconnect tracebacks while closing
            raise StudyStopped(f"the Dask scheduler at {self.address} was lost")

    def map_unordered(self, fn: Callable, items: Iterable) -> Iterator:
        """As :meth:`InProcessExecutor.map_unordered`, as tasks finish (each retried twice if its worker dies).

        Items are taken from ``items`` as tasks finish, :data:`IN_FLIGHT_PER_WORKER` per worker in flight (the
        worker count looked up every :data:`WORKER_COUNT_S`).
        Closing the iterator early cancels the tasks not yet finished.

        Raises
        ------
        KeyboardInterrupt
            After Ctrl-C (:attr:`interrupted`), once the tasks in flight are cancelled.
        StudyStopped
            If the scheduler is lost.
        """
        from distributed import as_completed  # Dask's distributed (~0.3 s) only for a cluster, never in-process

        items, most, counted_at = iter(items), IN_FLIGHT_PER_WORKER * self.n_workers, time.monotonic()
        done = as_completed()
        in_flight: set = set()
        try:
            while True:
                if time.monotonic() - counted_at > WORKER_COUNT_S and self.client.status == "running":   # joins
                    most, counted_at = IN_FLIGHT_PER_WORKER * self.n_workers, time.monotonic()
                room = most - len(in_flight)
                for item in itertools.islice(items, max(0, room)):
                    future = self.client.submit(fn, item, pure=False, retries=2)
                    in_flight.add(future)
                    done.add(future)
                if not in_flight:
                    return
                while not done.has_ready():
                    self._check(in_flight)
                    self.interrupted.wait(POLL_S)
                future = next(done)
                in_flight.discard(future)
                self._check([future])
                result = future.result()
                future.release()
                yield result
        finally:
            if in_flight and self.client.status == "running":
                self.client.cancel(list(in_flight))

    def map(self, fn: Callable, items: Iterable) -> list:
        """As :meth:`InProcessExecutor.map`, on the cluster (each task retried twice if its worker dies).

        Raises
        ------
        KeyboardInterrupt, StudyStopped
            As :meth:`map_unordered`.
        """
        futures = self.client.map(fn, list(items), pure=False, retries=2)
        try:
            while not all(f.done() for f in futures):
                self._check(futures)
                self.interrupted.wait(POLL_S)
            self._check(futures)
            return self.client.gather(futures)
        finally:
            if self.client.status == "running":
                self.client.cancel(futures)


@contextmanager
def open_executor(scheduler: str = LOCAL, workers: int | None = None):
    """The executor for ``--scheduler``, as a context manager that shuts down what it started.

    Parameters
    ----------
    scheduler : str, optional
        :data:`LOCAL` (an embedded LocalCluster of ``workers`` processes, one thread each),
        :data:`IN_PROCESS` (this process, no Dask), or the address of a running scheduler
        (``tcp://host:8786``).
    workers : int, optional
        Processes of the embedded LocalCluster, 1 to 4096; None: one per core. Not allowed with an address.

    Yields
    ------
    InProcessExecutor or DaskExecutor
        The executor, with ``address``, ``n_workers``, ``map`` and ``map_unordered``.

    Raises
    ------
    ParameterError
        If ``workers`` is out of range or given with an address, the scheduler is neither a
        keyword nor an address, or no scheduler answers at the address within 15 s.
    KeyboardInterrupt
        Ctrl-C, after the task that runs (in process) or once the cluster's tasks are cancelled and the
        executor is shut down (Ctrl-C is held while a LocalCluster starts and stops, so Dask never sees it
        half way).
    """
    if workers is not None:
        workers = check_int("--workers", workers, 1, 4096)
    with _sigint_as_flag() as interrupted:
        if scheduler == IN_PROCESS:
            yield InProcessExecutor(interrupted)
            return
        with _dask_executor(scheduler, workers, interrupted) as executor:
            if interrupted.is_set():         # Ctrl-C while the cluster started
                raise KeyboardInterrupt
            yield executor


@contextmanager
def _dask_executor(scheduler: str, workers: int | None, interrupted: threading.Event):
    from distributed import Client, LocalCluster  # Dask's distributed (~0.3 s) only for a cluster

    if scheduler == LOCAL:
        # Workers log at ERROR when the cluster shuts down around a running task (Ctrl-C); an error that matters
        # reaches this process as the task's exception.
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL, preload=[__name__])
        client = Client(cluster)
        try:
            yield DaskExecutor(client, f"LocalCluster ({len(cluster.workers)} workers)", interrupted)
        finally:
            client.close()
            cluster.close()
        return
    if workers is not None:
        raise ParameterError(f"--workers {workers} applies to the embedded LocalCluster; the cluster at "
                             f"{scheduler} has the workers that were started for it")
    if "://" not in scheduler:
        raise ParameterError(f"--scheduler = {scheduler!r} is not allowed; allowed: {LOCAL}, {IN_PROCESS} or an "
                             "address such as tcp://127.0.0.1:8786")
    try:
        client = Client(scheduler, timeout="15s")
    except (OSError, TimeoutError) as exc:
        raise ParameterError(f"--scheduler {scheduler}: no Dask scheduler answers there ({exc})") from None
    try:
        yield DaskExecutor(client, scheduler, interrupted)
    finally:
        client.close()


def plan_chunks(runs: Sequence[RunSpec], n_workers: int,
                chunk_sim_s: float = STEPPED_CHUNK_SIM_S) -> list[list[RunSpec]]:
    """Split runs into tasks: passive runs in batched groups (one effective plant each), the others in chunks.

    Each kind is split into at least :data:`TASKS_PER_WORKER` tasks per worker where it has
    enough runs.

    Parameters
    ----------
    runs : sequence of RunSpec
        The runs to do.
    n_workers : int
        Workers of the executor.
    chunk_sim_s : float, optional
        Most simulated seconds [s] of stepped runs per task (at least one run per task).

    Returns
    -------
    list of list of RunSpec
        The tasks: batched groups first (one plant and timing each), then the chunks of stepped runs.
    """
    constant = [run for run in runs if batchable(run)]
    stepped = [run for run in runs if not batchable(run)]
    tasks = TASKS_PER_WORKER * n_workers
    chunks = batch_groups(constant, max(MIN_BATCH_RUNS, min(MAX_GROUP_RUNS, math.ceil(len(constant) / tasks))))
    if stepped:
        mean_s = math.fsum(r.duration_s for r in stepped) / len(stepped)
        size = max(1, min(math.ceil(len(stepped) / tasks),
                          math.floor(chunk_sim_s / mean_s)))
        chunks += [stepped[i:i + size] for i in range(0, len(stepped), size)]
    return chunks


def study_work(study: Study) -> dict[str, tuple[int, float]]:
    """How many runs of each kind a study has and their simulated seconds, counted without generating the runs.

    Parameters
    ----------
    study : Study
        The study.

    Returns
    -------
    dict of str to (int, float)
        Keys of :data:`CORE_S_PER_SIM_S` (every quarter-car run is batched, a law's as a closed-loop lane;
        every run of an FE corner and of a vehicle stepped) -> (runs, simulated seconds [s]).
    """
    work = dict.fromkeys(CORE_S_PER_SIM_S, (0, 0.0))
    if isinstance(study, VehicleStudy):
        work["vehicle"] = work_of(study)
        return work
    durations = [road.scenario.duration_s for road in study.distinct_roads]
    for plant, settings in study.plant_settings:
        quarter_car = isinstance(plant.build(), QuarterCarParams)
        for ctrl in settings:
            kind = "FE corner" if not quarter_car else "batched" if ctrl.is_constant else "batched closed-loop"
            n, sim_s = work[kind]
            work[kind] = (n + len(durations), sim_s + math.fsum(durations))
    return work


def estimate_core_s(work: dict[str, tuple[int, float]]) -> float:
    """Core seconds [s] the runs of :func:`study_work` take at :data:`CORE_S_PER_SIM_S` (an estimate).

    Parameters
    ----------
    work : dict of str to (int, float)
        :func:`study_work`.

    Returns
    -------
    float
        The estimated work [core s].

    Examples
    --------
    100 FE-corner runs of 10 s at 0.025 core s per simulated second:

    >>> estimate_core_s({"FE corner": (100, 1000.0)})
    25.0
    """
    return math.fsum(CORE_S_PER_SIM_S[kind] * sim_s for kind, (_, sim_s) in work.items())


def _duration(seconds: float) -> str:
    """``42 s``, ``3.5 min``, ``2.1 h``."""
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.1f} min" if seconds < 5400 else \
        f"{seconds / 3600:.1f} h"


def describe_work(study: Study, n_workers: int | None = None) -> str:
    """The run count, its kinds and the estimated time, as said before a study starts.

    Parameters
    ----------
    study : Study
        The study.
    n_workers : int, optional
        Workers of the executor: the estimate is wall time on them; None: core time.

    Returns
    -------
    str
        E.g. ``"3285 runs (2600 closed-loop, 685 batched; 32850 simulated s): about 4.1 min on 2 workers"``.
    """
    work = study_work(study)
    kinds = ", ".join(f"{n} {kind}" for kind, (n, _) in work.items() if n)
    core_s = estimate_core_s(work)
    where = f"about {_duration(core_s / n_workers)} on {n_workers} worker{'s' * (n_workers != 1)}" if n_workers else \
        f"about {_duration(core_s)} of one core"
    return (f"{study.n_runs} runs ({kinds}; {math.fsum(s for _, s in work.values()):.0f} simulated s): {where} "
            "(estimated from the per-run costs of docs/benchmarks.md)")


def check_size(study: Study, max_runs: int | None) -> None:
    """Refuse a study of more than ``max_runs`` runs (the command line's limit without ``--yes``).

    Parameters
    ----------
    study : Study
        The study.
    max_runs : int or None
        Most runs allowed; None: no limit.

    Raises
    ------
    ParameterError
        If the study has more runs, with the count, the estimated core time and its factors.
    """
    if max_runs is not None and study.n_runs > max_runs:
        raise ParameterError(f"{study.name}: {describe_work(study)}; a study of more than {max_runs} runs starts "
                             f"only with --yes ({len(study.controllers)} controller settings x {len(study.plants)} "
                             f"plant variants x {len(study.roads)} roads)")


def execute_study(study: Study, out_dir: str | Path, executor, progress: bool = False,
                  log: Callable[[str], Any] = print, chunk_sim_s: float = STEPPED_CHUNK_SIM_S) -> pd.DataFrame:
    """Run every run of ``study`` not yet in ``out_dir``; rows stream to disk as chunks finish.

    The runs are generated :data:`WINDOW_RUNS` at a time, each window planned into tasks
    (:func:`plan_chunks`). A run that stops with a ParameterError (a plant state gone non-finite)
    becomes a row with ``status`` ``failed`` and its ``error``; the study goes on.

    Parameters
    ----------
    study : Study
        The study.
    out_dir : str or pathlib.Path
        Output folder; runs whose keys are already in its intact chunks are skipped (resume).
    executor : InProcessExecutor or DaskExecutor
        Where the tasks run (:func:`open_executor`).
    progress : bool, optional
        Show a progress bar.
    log : callable, optional
        Called with each log line.
    chunk_sim_s : float, optional
        Most simulated seconds [s] of stepped runs per task, > 0.

    Returns
    -------
    pandas.DataFrame
        The consolidated results (:meth:`.store.ResultStore.consolidate`), one row per run, study order.

    Raises
    ------
    ParameterError
        If ``out_dir`` cannot be created or ``chunk_sim_s`` is not positive.
    StudyInterrupted
        On Ctrl-C (or a KeyboardInterrupt of the executor), saying how many runs are saved.
    StudyStopped
        If the executor's scheduler is lost, saying how many runs are saved.
    """
    chunk_sim_s = check_positive("--chunk-seconds", chunk_sim_s, "s")
    store = ResultStore(out_dir, log)
    if study.path is not None and study.path.resolve() != (store.dir / "study.yaml").resolve():
        shutil.copyfile(study.path, store.dir / "study.yaml")     # what produced these rows
    done = store.finished_keys()
    if done:
        log(f"[study] {len(done)} finished runs in {store.chunks_dir}: the study's are not run again")
    task = _ChunkTask(study.stress)
    saved = [0]         # runs on disk: skipped ones and those written here

    def todo() -> Iterator[RunSpec]:
        for run in study.iter_runs():
            if run.key in done:
                saved[0] += 1
                bar.update(1)
            else:
                yield run

    with tqdm(total=study.n_runs, unit="run", desc=study.name, disable=not progress) as bar:
        runs = todo()
        tasks = (chunk for window in iter(lambda: list(itertools.islice(runs, WINDOW_RUNS)), [])
                 for chunk in plan_chunks(window, executor.n_workers, chunk_sim_s))
        try:
            for rows in executor.map_unordered(task, tasks):
                store.write_chunk(rows)
                saved[0] += len(rows)
                bar.update(len(rows))
        except KeyboardInterrupt:
            raise StudyInterrupted(saved[0], study.n_runs, store.chunks_dir) from None
        except StudyStopped as exc:
            raise StudyStopped(f"{exc}; {saved[0]} of {study.n_runs} runs are saved in {store.chunks_dir}") from None
    table = store.consolidate(study)
    n_failed = int((table["status"] != STATUS_OK).sum())
    if n_failed:
        log(f"[study] {n_failed} of {len(table)} runs failed (status 'failed', the reason in 'error'; listed in "
            "the report, left out of its verdicts and statistics)")
    return table


class _ChunkTask:
    """``run_chunk`` with the study's stress settings: a picklable callable of one chunk.

    A chunk that stops with a ParameterError is run again one run at a time, so only the runs that
    raise it become failed rows (:func:`.runs.failed_row`); every run gives the same numbers alone.
    """

    def __init__(self, stress):
        self.stress = stress

    def __call__(self, runs: Sequence[RunSpec]) -> list[dict]:
        try:
            return run_chunk(runs, self.stress)
        except ParameterError:
            rows = []
            for run in runs:
                try:
                    rows += run_chunk([run], self.stress)
                except ParameterError as exc:
                    rows.append(failed_row(run, exc))
            return rows


def run_study(study: Study, out_dir: str | Path, scheduler: str = LOCAL, workers: int | None = None,
              optimize: bool = False, report: bool = True, progress: bool = False,
              log: Callable[[str], Any] = print, chunk_sim_s: float = STEPPED_CHUNK_SIM_S,
              max_runs: int | None = None) -> pd.DataFrame:
    """Tune (with ``optimize`` and an ``optimize`` section), run and report a study.

    Before the runs it says their count and the estimated time (:func:`describe_work`).

    Parameters
    ----------
    study : Study
        The study (:func:`.design.load_study`).
    out_dir : str or pathlib.Path
        Output folder: ``results.parquet``/``.csv``, ``chunks/``, ``report.md``/``.html`` and
        ``figures/``, and with ``optimize`` ``tuning.json`` and ``tuned_<preset>.yaml``.
    scheduler : str, optional
        As in :func:`open_executor`.
    workers : int, optional
        As in :func:`open_executor`.
    optimize : bool, optional
        First tune the controller of the study's ``optimize`` section and add the tuned setting.
    report : bool, optional
        Write the report.
    progress : bool, optional
        Show a progress bar.
    log : callable, optional
        Called with each log line.
    chunk_sim_s : float, optional
        Most simulated seconds [s] of stepped runs per task.
    max_runs : int, optional
        Refuse a study of more runs before anything starts (:func:`check_size`; the command line's
        :data:`MAX_RUNS_UNCONFIRMED` without ``--yes``); None: no limit.

    Returns
    -------
    pandas.DataFrame
        The results table, one row per run in study order, as written to ``out_dir/results.parquet``.

    Raises
    ------
    ParameterError
        If ``optimize`` is asked of a study without an ``optimize`` section, the study has more than
        ``max_runs`` runs, or as :func:`open_executor` and :func:`execute_study`.
    StudyInterrupted, StudyStopped
        As :func:`execute_study`.
    """
    out = Path(out_dir)
    if optimize and study.optimize is None:
        raise ParameterError(f"--optimize: study {study.name} has no 'optimize' section (preset, ranges, weights)")
    check_size(study, max_runs)
    with open_executor(scheduler, workers) as executor:
        log(f"[study] {study.name}{' and a tuning' if optimize else ''} on {executor.address}: "
            f"{describe_work(study, executor.n_workers)}")
        if optimize:
            ResultStore(out)   # creates the folder, or says why it cannot
            tuned = tune(study.optimize, study.plants[0], study.roads, executor, out, log)
            study = study.with_controllers([tuned])
        table = execute_study(study, out, executor, progress, log, chunk_sim_s)
        if report:      # while the cluster is up: its workers draw the figures
            log(f"[study] report: {write_report(study, table, out, executor)}")
    return table
