"""How many threads numpy's BLAS may use: one.

Decision: every product the run time computes in numpy is small (a 112-frame window of 315
features through the generator's 48 principal axes, a retrieval window's scores), and OpenBLAS's
own thread pool, on two cores that onnxruntime and CTranslate2 already keep busy, makes each one
about 100x slower: one basis decode took 15 ms with OpenBLAS's default threads and 0.09 ms on
one, which was more than half of the generator's time in a take. onnxruntime and CTranslate2
have their own thread settings (``threads`` of the loaders).
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits


def single_threaded_blas() -> None:
    """Limit this process's BLAS to one thread (for the process's lifetime, not a scope)."""
    threadpool_limits(limits=1, user_api="blas")
