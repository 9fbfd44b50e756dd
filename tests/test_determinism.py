"""wrt_drake pins BLAS to one thread (wrt_drake/determinism.py): a product split over threads sums in another
order, so a belief update on 1 and on 2 threads differs in the last bit, and an episode with it."""

import os
import subprocess
import sys

import pytest

PROBE = ("import json, threadpoolctl, os; {imports}; "
         "print(json.dumps([[i['user_api'], i['num_threads']] for i in threadpoolctl.threadpool_info()]))")


def _blas_threads(imports: str, **env) -> list[int]:
    environment = {key: value for key, value in os.environ.items()
                   if key not in ("WRT_DRAKE_BLAS_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    environment.update(env)
    out = subprocess.run([sys.executable, "-c", PROBE.format(imports=imports)], env=environment,
                         capture_output=True, text=True, check=True).stdout
    import json

    return [threads for api, threads in json.loads(out) if api == "blas"]


@pytest.mark.parametrize("imports", ["import wrt_drake, numpy", "import numpy, wrt_drake"],
                         ids=["wrt_drake first", "numpy first"])
def test_importing_wrt_drake_runs_blas_on_one_thread(imports):
    threads = _blas_threads(imports, OPENBLAS_NUM_THREADS="2")
    assert threads and all(count == 1 for count in threads), threads


def test_the_thread_count_can_be_asked_for():
    assert set(_blas_threads("import wrt_drake, numpy", WRT_DRAKE_BLAS_THREADS="2")) == {2}


@pytest.mark.parametrize("value", ["0", "two", "-1"])
def test_a_bad_thread_count_is_refused_by_name(value, monkeypatch):
    from wrt_drake.determinism import blas_threads

    monkeypatch.setenv("WRT_DRAKE_BLAS_THREADS", value)
    with pytest.raises(ValueError, match=f"WRT_DRAKE_BLAS_THREADS={value!r}"):
        blas_threads()
