"""pytest configuration for the nbval run of the course notebooks.

Two differences between nbval 0.11 and Jupyter are evened out here, so that a notebook executed in
JupyterLab or by ``scripts/execute_notebooks.py`` (nbclient) stores exactly what nbval produces:

1. **The matplotlib backend.** The README's test command sets ``MPLBACKEND=Agg`` for the test
   process. A kernel started by nbval inherits the environment, and ipykernel selects its inline
   backend only when ``MPLBACKEND`` is unset, so the notebooks would draw no figures and nbval
   would report the stored ``image/png`` outputs as missing. While an nbval item (and with it the
   notebook's kernel) is being set up, the inline backend is selected; the test process keeps its
   own backend.
2. **A trailing ``;``.** nbval 0.10+ executes cells with ``store_history=False``, and IPython
   decides whether a trailing ``;`` silences a cell's result by looking at the stored history, so
   under nbval ``ax.legend();`` still emits ``<matplotlib.legend.Legend at 0x...>``
   (nbval issue #194, IPython issue #14162). The notebook kernel's client is therefore asked to
   store history, as Jupyter and nbclient do.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Generator
from typing import Any

import pytest

INLINE_BACKEND = "module://matplotlib_inline.backend_inline"


def _store_history(execute: Callable[..., str]) -> Callable[..., str]:
    def execute_with_history(code: str, *args: Any, **kwargs: Any) -> str:
        kwargs["store_history"] = True
        return execute(code, *args, **kwargs)

    execute_with_history.stores_history = True  # type: ignore[attr-defined]
    return execute_with_history


@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item: pytest.Item) -> Generator[None, None, None]:
    """Start notebook kernels with the inline backend and honour a trailing ``;``."""
    saved = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = INLINE_BACKEND
    try:
        result = yield
    finally:
        if saved is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = saved
    kernel = getattr(item.parent, "kernel", None)
    client = getattr(kernel, "kc", None)
    if client is not None and not getattr(client.execute, "stores_history", False):
        client.execute = _store_history(client.execute)
    return result
