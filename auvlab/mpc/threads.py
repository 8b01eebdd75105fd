"""One BLAS thread for the duration of a controller step, without a lasting global change.

The MPC's linear algebra is small (a 15 × 15 matrix exponential, products of a few hundred rows):
OpenBLAS's worker threads only add synchronisation there, and on a 2-core machine a step was
measured 2.2× (Np = 80) to 5.4× (Np = 160) slower with two threads than with one.
:func:`threadpoolctl.threadpool_limits` fixes that around a whole loop
(:func:`auvlab.simulate.one_blas_thread`), but entering it costs 1–2 ms (it scans the loaded
libraries), as much as a whole step at a short horizon.

:class:`BlasThreads` scans the libraries once (per process, at the first use) and then, on each
entry, reads each library's thread count and sets it to the limit only where it differs,
restoring the caller's count on exit: a few microseconds per step, and nothing changes for the
rest of the caller's program. The controllers use it in every :meth:`step`
(``controller.blas_threads``, default 1; None leaves the threads alone).
"""

from __future__ import annotations

import functools
from types import TracebackType
from typing import Any

__all__ = ["BlasThreads"]


@functools.lru_cache(maxsize=1)
def _libraries() -> tuple[Any, ...]:
    """The BLAS and OpenMP libraries loaded in this process (threadpoolctl's scan, once)."""
    from threadpoolctl import ThreadpoolController

    return tuple(ThreadpoolController().lib_controllers)


class BlasThreads:
    """A re-entrant context that limits the BLAS/OpenMP threads to ``n`` and then restores them.

    Parameters
    ----------
    n : int, default 1
        The thread count inside the context.

    Notes
    -----
    Libraries loaded after the first use (a package imported later that brings its own BLAS) are
    not limited: the scan is made once. The limit is process-wide while a step runs (OpenBLAS has
    one thread pool per process), so another Python thread doing linear algebra at the same time
    also runs with ``n`` threads until the step ends.

    Examples
    --------
    >>> import numpy as np
    >>> with BlasThreads(1):
    ...     float(np.linalg.det(np.eye(3)))
    1.0
    """

    def __init__(self, n: int = 1) -> None:
        self.n = int(n)
        self._saved: list[list[tuple[Any, int]]] = []
        _libraries()  # the scan (once per process, ~15 ms) here, not in the first context

    def __enter__(self) -> BlasThreads:
        changed = []
        for lib in _libraries():
            current = lib.get_num_threads()
            if current is not None and current != self.n:
                lib.set_num_threads(self.n)
                changed.append((lib, current))
        self._saved.append(changed)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for lib, count in reversed(self._saved.pop()):
            lib.set_num_threads(count)
