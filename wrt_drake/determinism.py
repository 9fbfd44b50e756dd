"""Pins the BLAS library numpy calls to one thread and, where it is safe, one kernel, so that a result is a
function of its inputs and not of the machine's core count or CPU model.

Why: the belief's blur (:func:`wrt_drake.belief.transition.separable_blur`) and other matrix products run in
OpenBLAS. OpenBLAS splits a product over its threads, and the split changes the order of the floating-point
sums, so the same update on 1 and on 2 threads differs in the last bit (measured: 15 of 114 replayed belief
updates), and contact amplifies a last bit into another episode. Its ``DYNAMIC_ARCH`` builds also pick their
kernels by CPU model at load time (Haswell, SkylakeX, Zen, ...), with the same effect across machines. One
thread is also faster here: a campaign runs one episode per core, and a blur that takes 2.4 ms on one thread
took 86 ms on two threads of a loaded 2-core machine.

:func:`pin_numerics` (called when :mod:`wrt_drake` is imported) does three things:

- sets ``OPENBLAS_NUM_THREADS`` and ``MKL_NUM_THREADS``, which every BLAS loaded afterwards reads (numba's
  own threads are set apart: :mod:`wrt_drake.experiments.executors`);
- limits the BLAS libraries already loaded (numpy's, when numpy was imported first) with ``threadpoolctl``;
- on an x86-64 CPU with AVX2, sets ``OPENBLAS_CORETYPE=Haswell`` (unless already set), the kernel set every
  such CPU can run. This takes effect only if numpy was not imported yet (the ``wrt-drake`` command, its
  campaign workers and the test suite import :mod:`wrt_drake` first).

``WRT_DRAKE_BLAS_THREADS=N`` asks for N threads instead (results may then differ in the last bit); the
process-wide BLAS variables are overwritten so that a stray ``OPENBLAS_NUM_THREADS`` cannot change a result.
"""

from __future__ import annotations

import os
import platform
import sys

#: How many BLAS threads, unless ``WRT_DRAKE_BLAS_THREADS`` says otherwise.
DEFAULT_BLAS_THREADS = 1
#: The OpenBLAS kernel set pinned on x86-64 CPUs with AVX2.
X86_CORETYPE = "Haswell"
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def blas_threads() -> int:
    """The BLAS thread count asked for: ``WRT_DRAKE_BLAS_THREADS`` (a positive integer) or 1."""
    text = os.environ.get("WRT_DRAKE_BLAS_THREADS", "").strip()
    if not text:
        return DEFAULT_BLAS_THREADS
    try:
        threads = int(text)
    except ValueError:
        threads = 0
    if threads < 1:
        raise ValueError(f"WRT_DRAKE_BLAS_THREADS={text!r}: must be a positive integer")
    return threads


def _cpu_has_avx2() -> bool:
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("flags"):
                    return "avx2" in line.split()
    except OSError:
        pass
    return False


def pin_numerics() -> None:
    """Pin the BLAS threads (and, on x86-64 with AVX2, the OpenBLAS kernels): see the module docstring."""
    threads = blas_threads()
    for variable in THREAD_VARIABLES:
        os.environ[variable] = str(threads)
    if "numpy" not in sys.modules and _cpu_has_avx2():
        os.environ.setdefault("OPENBLAS_CORETYPE", X86_CORETYPE)
    if "numpy" in sys.modules:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=threads, user_api="blas")
