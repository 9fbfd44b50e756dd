"""Where trials run: a local process pool, or a Dask distributed cluster.

Both have one method, ``run(trials, trial_fn)``: it runs ``trial_fn(trial)`` for every trial (plain dicts,
see :meth:`Trial.to_dict`) and yields each record as soon as it is finished, in completion order. Only the
caller (the main process) writes records, so a worker can never leave anything half-recorded. At most
``window`` trials are submitted ahead; closing the generator (or Ctrl-C in the caller) stops submitting,
cancels what is queued and stops the workers: the trials in flight are simply not recorded.

A trial whose worker dies (killed, out of memory, a crash in native code) is run again; one that was
running in a worker that died ``max_attempts`` times is recorded as failed, ``error: worker died ...``,
so a single poisonous trial cannot stall the campaign.

The other way round, a local worker never outlives the main process: killed with ``kill -9`` (which runs
no clean-up), the main process leaves its workers nothing to do, so each worker ends itself
(:func:`die_with_parent`): on Linux the kernel sends it ``SIGKILL`` when its parent dies
(``prctl(PR_SET_PDEATHSIG)``), and on every platform a watchdog thread waits on the pipe that
``multiprocessing`` holds open to the parent and exits the worker when it closes. Only the main process
writes records, so nothing is lost: ``--resume`` runs the trials that were in flight again.
"""

from __future__ import annotations

import asyncio
import collections
import ctypes
import hashlib
import multiprocessing
import os
import signal
import sys
import threading
import uuid
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterable, Iterator

from wrt_drake.experiments.trial import error_record

#: How many times a trial may be in a worker that dies before it is recorded as an error.
MAX_ATTEMPTS = 3
#: A local worker is replaced by a fresh process after this many trials: a Drake episode leaves some memory
#: behind in the process (about 14 MB each, measured: 9.6 GB per worker after 660 episodes), which would
#: exhaust the machine in a long campaign. Re-spawning costs a few seconds of imports per this many trials.
TRIALS_PER_WORKER = 25


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the OS has one, else the machine's)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:   # macOS, Windows
        return max(1, os.cpu_count() or 1)


#: ``prctl`` option: the signal the kernel sends this process when its parent dies (linux/prctl.h).
PR_SET_PDEATHSIG = 1
#: Exit status of a worker whose watchdog found its parent gone.
ORPHANED_EXIT_STATUS = 70


def _kernel_parent_death_signal() -> bool:
    """Ask Linux to ``SIGKILL`` this process when its parent dies; False where ``prctl`` is not available.

    The kernel tracks the parent *thread* that started the process: the pool starts its workers from the
    thread that submits (the main process's generator) or from its own manager thread, both of which live
    as long as the pool."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _watch_parent(parent) -> None:
    """Block until the parent process ends (its sentinel, a pipe ``multiprocessing`` holds open in the parent,
    reads end-of-file), then end this worker at once."""
    parent.join()
    os._exit(ORPHANED_EXIT_STATUS)


def die_with_parent(parent_pid: int) -> None:
    """Make this worker process end when the process ``parent_pid`` that started it dies: the kernel's
    parent-death signal on Linux, plus a daemon watchdog thread on every platform (also the fallback where
    the first is missing, and a second line if the worker's threads are all stuck in native code). A parent
    that died before this ran (the worker was re-parented already) ends the worker here."""
    _kernel_parent_death_signal()
    parent = multiprocessing.parent_process()
    if os.getppid() != parent_pid or (parent is not None and not parent.is_alive()):
        os._exit(ORPHANED_EXIT_STATUS)
    if parent is not None:
        threading.Thread(target=_watch_parent, args=(parent,), name="wrt-drake-parent-watchdog",
                         daemon=True).start()


def _start_worker(numba_threads: int, parent_pid: int | None = None):
    """A pool worker's set-up: it ends when the main process ``parent_pid`` dies (:func:`die_with_parent`),
    leaves Ctrl-C to the main process, which stops the workers itself (no tracebacks from workers), and runs
    numba's parallel loops on ``numba_threads`` threads, its share of the cores: ``workers`` processes each
    with a thread per core would oversubscribe the machine (measured on 2 cores, two concurrent RRG-Info
    episodes: 3.6 s -> 2.8 s each with one numba thread per worker). The loops write disjoint outputs, so the
    thread count does not change any result."""
    if parent_pid is not None:
        die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import numba

    numba.set_num_threads(max(1, min(numba_threads, numba.config.NUMBA_NUM_THREADS)))


class LocalPool:
    """A ``concurrent.futures.ProcessPoolExecutor`` of ``workers`` processes (default: all cores), started with
    the ``spawn`` method (each worker is a fresh interpreter: nothing of Drake is inherited by fork)."""

    def __init__(self, workers: int | None = None, max_attempts: int = MAX_ATTEMPTS):
        self.workers = max(1, int(workers or available_cores()))
        self.max_attempts = max_attempts

    def describe(self) -> str:
        return f"local process pool, {self.workers} worker(s)"

    def run(self, trials: Iterable[dict], trial_fn: Callable[[dict], dict]) -> Iterator[dict]:
        pending = collections.deque(trials)
        attempts = collections.Counter()
        window = 2 * self.workers
        context = multiprocessing.get_context("spawn")
        while pending:
            recycle = {"max_tasks_per_child": TRIALS_PER_WORKER} if sys.version_info >= (3, 11) else {}
            pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=context, initializer=_start_worker,
                                       initargs=(max(1, available_cores() // self.workers), os.getpid()),
                                       **recycle)
            in_flight: dict = {}
            finished = False   # all of this pool's trials yielded: shut it down gently
            try:
                while pending or in_flight:
                    broken = False
                    while pending and len(in_flight) < window:
                        try:
                            future = pool.submit(trial_fn, pending[0])
                        except BrokenProcessPool:   # a worker died since the last wait
                            broken = True
                            break
                        in_flight[future] = pending.popleft()
                    done, _ = wait(in_flight, return_when=FIRST_COMPLETED) if in_flight else (set(), set())
                    for future in done:
                        trial = in_flight.pop(future)
                        try:
                            record = future.result()
                        except BrokenProcessPool:
                            broken = True
                            in_flight[future] = trial   # handled with the rest of the pool's trials below
                            continue
                        except Exception as error:   # the trial function itself failed in the worker
                            record = error_record(trial, error)
                        yield record
                    if broken:
                        # A worker died: every trial still in this pool is lost; run them again in a new pool.
                        lost = list(in_flight.values())
                        in_flight.clear()
                        for trial in reversed(lost):
                            attempts[trial["trial_id"]] += 1
                            if attempts[trial["trial_id"]] >= self.max_attempts:
                                yield error_record(trial, f"worker died {attempts[trial['trial_id']]} times while "
                                                          "running this trial")
                            else:
                                pending.appendleft(trial)
                        break
                else:
                    finished = True
            finally:
                _stop(pool, graceful=finished)


def _stop(pool: ProcessPoolExecutor, graceful: bool) -> None:
    """Shut a pool down; unless ``graceful``, cancel its queue and terminate its workers at once."""
    if graceful:
        pool.shutdown(wait=True)
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5)


class DaskCluster:
    """The trials on a running Dask distributed cluster at ``address`` (``tcp://host:port``).

    Every worker must be able to import this package (the same environment) and should run one thread
    (``dask worker ADDRESS --nthreads 1 --nworkers N``): an episode holds the interpreter for its whole run.
    With several workers per machine, start them with ``NUMBA_NUM_THREADS`` = cores / workers (as the local
    pool does for its own workers) so that numba's parallel loops do not oversubscribe the cores.
    The scheduler reruns the tasks of a worker that dies; after ``max_attempts`` such deaths a trial is
    recorded as an error (Dask's ``KilledWorker``, governed by ``distributed.scheduler.allowed-failures``).
    """

    def __init__(self, address: str, max_attempts: int = MAX_ATTEMPTS, connect_timeout_s: float = 30.0):
        self.address = address
        self.max_attempts = max_attempts
        self.connect_timeout_s = connect_timeout_s

    def describe(self) -> str:
        return f"Dask cluster at {self.address}"

    def run(self, trials: Iterable[dict], trial_fn: Callable[[dict], dict]) -> Iterator[dict]:
        from distributed import Client, as_completed
        from distributed.scheduler import KilledWorker

        pending = collections.deque(trials)
        cancelled = collections.Counter()
        client = Client(self.address, timeout=f"{self.connect_timeout_s}s", set_as_default=False)
        in_flight: dict = {}
        completed = as_completed(loop=client.loop)   # this client's loop: never another client's

        def top_up():
            while pending and len(in_flight) < window:
                trial = pending.popleft()
                stem = hashlib.sha256(trial["trial_id"].encode()).hexdigest()[:16]
                future = client.submit(trial_fn, trial, key=f"wrt-trial-{stem}-{uuid.uuid4().hex[:8]}", pure=False)
                in_flight[future] = trial
                completed.add(future)

        try:
            threads = sum(client.nthreads().values()) or 1
            window = max(4, 2 * threads)
            top_up()
            for future in completed:
                trial = in_flight.pop(future)
                status = future.status
                if status == "finished":
                    record = future.result()
                elif status == "cancelled" and cancelled[trial["trial_id"]] + 1 < self.max_attempts:
                    cancelled[trial["trial_id"]] += 1   # e.g. the scheduler lost it: submit it again
                    future.release()
                    pending.appendleft(trial)
                    top_up()
                    continue
                else:
                    try:
                        error = future.exception()
                    except (Exception, asyncio.CancelledError) as cancelled_error:   # a cancelled future
                        error = cancelled_error
                    if isinstance(error, KilledWorker):
                        record = error_record(trial, f"worker died while running this trial ({error})")
                    else:
                        record = error_record(trial, error)
                future.release()
                yield record
                top_up()
        finally:
            for future in in_flight:
                future.cancel()
            client.close()


def make_executor(workers: int | None = None, scheduler: str | None = None):
    """The executor the command line asks for: a Dask cluster when ``scheduler`` is given, else a local pool."""
    if scheduler:
        return DaskCluster(scheduler)
    return LocalPool(workers)
