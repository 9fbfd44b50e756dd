"""Shared test set-up: the ``slow`` marker, the run on every core (pytest-xdist), and one cache per run.

``make test`` runs everything on all usable cores (``-n auto``); ``make test-fast`` leaves out the tests
marked ``slow`` (``-m "not slow"``). Under xdist:

- ``-n auto`` means this process's usable cores (its CPU affinity, :func:`available_cores`), not xdist's
  default of the machine's physical cores;
- each worker runs numba's parallel loops on its share of the cores (the loops write disjoint outputs, so
  the thread count changes no result; several workers each with a thread per core would oversubscribe);
- the tests marked ``slow`` are handed out first, so the long tests start at once and the quick ones fill
  the cores at the end; the tests of a module that share an expensive module fixture are one
  ``xdist_group`` (``--dist loadgroup``), so that fixture is built on one worker only;
- the workers share one private cache folder when ``WRT_DRAKE_CACHE`` is not set: every cache entry is
  written atomically (:func:`wrt_drake.cache.atomic_write_bytes`), so concurrent writers of one entry
  are safe, and each entry is computed about once per run instead of once per worker.

Nothing else is shared between workers: Meshcat picks a free port (7000 upwards), ``memq://`` LCM buses
exist inside one process, the Dask cluster and the notebook kernel take free ports, and every test writes
into its own ``tmp_path``.
"""

import os

import pytest

import wrt_drake  # noqa: F401  (first, so that it pins BLAS before numpy loads: wrt_drake/determinism.py)

SLOW = "slow"


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        f"{SLOW}: a Drake-heavy test (closed-loop episodes, a Drake run per object, the notebook, the Dask "
        "cluster, LCM loopback episodes, or anything over about 5 s); `make test-fast` leaves these out")
    # pytest-xdist registers this one too; registered here as well so that --strict-markers accepts it
    # when the suite runs without xdist (`-p no:xdist`).
    config.addinivalue_line("markers", "xdist_group(name): run these tests on one xdist worker (--dist loadgroup)")
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if os.environ.get("PYTEST_XDIST_WORKER") and workers > 1:
        import numba

        from wrt_drake.experiments.executors import available_cores

        numba.set_num_threads(max(1, min(available_cores() // workers, numba.config.NUMBA_NUM_THREADS)))


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker per core this process may run on."""
    from wrt_drake.experiments.executors import available_cores

    return available_cores()


def pytest_collection_modifyitems(config, items):
    """Under xdist, the ``slow`` tests first (a stable sort: collected order otherwise), so the long tests
    start at once and the quick ones fill both cores at the end. Every worker collects and sorts alike, as
    xdist requires. A module whose slow and quick tests share an expensive module fixture keeps them on one
    worker with an ``xdist_group`` mark (``--dist loadgroup``), so the fixture is built once."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        items.sort(key=lambda item: item.get_closest_marker(SLOW) is None)


@pytest.fixture(scope="session", autouse=True)
def _session_cache(tmp_path_factory):
    """A private cache folder for this run (derived data never touches the user's cache), unless
    ``WRT_DRAKE_CACHE`` is set (``make test`` sets it to the checkout's ``.cache``). Under xdist the workers
    share the folder beside their own temporary roots."""
    if "WRT_DRAKE_CACHE" not in os.environ:
        root = tmp_path_factory.getbasetemp()
        if os.environ.get("PYTEST_XDIST_WORKER"):
            root = root.parent          # the run's root, shared by every worker (basetemp is root/popen-gwN)
        folder = root / "wrt_drake_cache"
        folder.mkdir(exist_ok=True)
        os.environ["WRT_DRAKE_CACHE"] = str(folder)
    yield

