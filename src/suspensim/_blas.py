"""One BLAS thread for the small matrices of a closed loop (a ground-floor helper)."""

from __future__ import annotations

import functools

from threadpoolctl import ThreadpoolController

__all__ = ["one_blas_thread"]


@functools.lru_cache(maxsize=1)
def _pools() -> ThreadpoolController:
    return ThreadpoolController()


def one_blas_thread():
    """A context in which BLAS runs on the calling thread only.

    The closed loop's matrices have 4 to 30 rows: a multi-threaded OpenBLAS spends its
    time waking and synchronising threads, which on a busy 2-core machine made one 6 x 6
    matrix exponential take 5-10 ms instead of 0.05 ms, and a study chunk run 10 times
    slower. Parallelism comes from the kernel's lanes and the study's chunks instead.
    """
    return _pools().limit(limits=1, user_api="blas")
