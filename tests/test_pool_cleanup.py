"""A killed campaign leaves no processes behind: the local pool's workers end when the main process dies.

Each test starts a parent process (a small script in a subprocess) that starts workers, waits until every
worker is really running (it has written its pid into a file), then ``SIGKILL``s the parent, which runs no
clean-up at all, and checks that every worker has ended within a few seconds (re-parented workers would
otherwise live on, doing nothing, until killed by hand)."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil  # a dependency of dask.distributed
import pytest

pytestmark = [pytest.mark.skipif(os.name != "posix", reason="SIGKILL and re-parenting are POSIX"),
              pytest.mark.xdist_group("process_pools")]   # pools start in turn on one xdist worker

REPO = Path(__file__).resolve().parents[1]

#: A module the spawned workers import: a "trial" that records its worker's pid, then sleeps for a minute.
HELPERS = '''
import os
import time
from pathlib import Path


def sleeping_trial(trial):
    Path(trial["marks"], f"{os.getpid()}.started").write_text("")
    time.sleep(60)
    return {"trial_id": trial["trial_id"]}


def watchdog_only_child(parent_pid, marks):
    """A worker whose only protection is the watchdog thread (no kernel parent-death signal)."""
    from wrt_drake.experiments import executors

    executors._kernel_parent_death_signal = lambda: False
    executors.die_with_parent(parent_pid)
    Path(marks, f"{os.getpid()}.started").write_text("")
    time.sleep(60)
'''

POOL_PARENT = '''
import sys
from wrt_drake.experiments.executors import LocalPool
from helpers import sleeping_trial

if __name__ == "__main__":
    trials = [{"trial_id": str(i), "marks": sys.argv[1]} for i in range(6)]
    for record in LocalPool(workers=2).run(trials, sleeping_trial):
        print(record, flush=True)
'''

WATCHDOG_PARENT = '''
import multiprocessing
import os
import sys
import time
from helpers import watchdog_only_child

if __name__ == "__main__":
    context = multiprocessing.get_context("spawn")
    children = [context.Process(target=watchdog_only_child, args=(os.getpid(), sys.argv[1])) for _ in range(2)]
    for child in children:
        child.start()
    time.sleep(120)
'''


def _alive(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie, dead but not yet reaped by its new parent, is not)."""
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _kill_parent_and_find_survivors(tmp_path: Path, parent_code: str, workers: int = 2) -> list[int]:
    (tmp_path / "helpers.py").write_text(textwrap.dedent(HELPERS))
    (tmp_path / "parent.py").write_text(textwrap.dedent(parent_code))
    marks = tmp_path / "marks"
    marks.mkdir()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), str(REPO), os.environ.get("PYTHONPATH", "")]))
    parent = subprocess.Popen([sys.executable, str(tmp_path / "parent.py"), str(marks)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list(marks.glob("*.started"))) < workers:
            assert parent.poll() is None, parent.communicate()
            assert time.monotonic() < deadline, "the workers never started"
            time.sleep(0.1)
        pids = sorted(int(p.name.split(".")[0]) for p in marks.glob("*.started"))
        assert len(pids) == workers and all(_alive(pid) for pid in pids)
        assert {c.pid for c in psutil.Process(parent.pid).children()} >= set(pids)   # the parent's own workers
        parent.send_signal(signal.SIGKILL)
        parent.communicate(timeout=30)
        deadline = time.monotonic() + 5.0
        while any(_alive(pid) for pid in pids) and time.monotonic() < deadline:
            time.sleep(0.05)
        return [pid for pid in pids if _alive(pid)]
    finally:
        try:   # never leave anything behind, whatever the outcome
            os.killpg(parent.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


@pytest.mark.slow
def test_the_pool_workers_end_when_the_main_process_is_killed(tmp_path):
    survivors = _kill_parent_and_find_survivors(tmp_path, POOL_PARENT)
    assert survivors == [], f"workers {survivors} outlived the killed main process"


@pytest.mark.slow
def test_the_watchdog_alone_ends_a_worker_whose_parent_is_killed(tmp_path):
    """Where the kernel has no parent-death signal (not Linux), the watchdog thread still ends the worker."""
    survivors = _kill_parent_and_find_survivors(tmp_path, WATCHDOG_PARENT)
    assert survivors == [], f"workers {survivors} outlived the killed parent"
