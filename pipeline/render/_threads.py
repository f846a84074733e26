"""How the numba kernels use the cores: serial ``nogil`` kernels, split over a small thread pool when safe.

numba's parallel regions (``prange``) run on an OpenMP runtime separate from torch's. With OpenMP's default
(active) wait policy, torch's idle workers spin after every torch op and fight those regions for the cores:
measured here, a 10k-face 8-view mesh step took 8.9 s that way, 0.88 s with ``OMP_WAIT_POLICY=PASSIVE`` and
1.03 s single-threaded. So the kernels are plain serial functions that release the GIL, and a chunk of work
(views, tiles) goes to each of a few Python threads only when the policy was passive when torch loaded
(``pipeline.render`` sets it if imported before torch); otherwise everything runs on the calling thread.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import numpy as np


def prefer_passive_openmp() -> None:
    """Ask OpenMP for sleeping idle threads, if torch has not loaded its runtime yet (the setting is read once)."""
    if "torch" not in sys.modules:
        os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def parallel_kernels_allowed() -> bool:
    return os.environ.get("OMP_WAIT_POLICY", "").upper() == "PASSIVE"


@lru_cache(maxsize=1)
def _pool() -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=max(1, (os.cpu_count() or 1) - 1), thread_name_prefix="render-kernel")


def run_chunks(kernel: Callable[[int, int], None], n_items: int, min_chunk: int = 1,
               weights: np.ndarray | None = None) -> None:
    """Call ``kernel(start, stop)`` over ``[0, n_items)``: in one call, or one chunk per core when allowed.

    ``weights`` (``[n_items]``, the expected cost of each item) makes the chunks equal in cost, not in count.
    """
    workers = os.cpu_count() or 1
    if n_items <= min_chunk or workers == 1 or not parallel_kernels_allowed():
        kernel(0, n_items)
        return
    n_chunks = min(workers, max(1, n_items // min_chunk))
    if weights is None:
        bounds = [n_items * i // n_chunks for i in range(n_chunks + 1)]
    else:
        cumulative = np.cumsum(weights, dtype=np.float64)
        cuts = np.searchsorted(cumulative, cumulative[-1] * np.arange(1, n_chunks) / n_chunks)
        bounds = [0, *(int(c) for c in cuts), n_items]
    chunks = [(start, stop) for start, stop in zip(bounds[:-1], bounds[1:]) if stop > start]
    # The calling thread takes the last chunk itself: one hand-off fewer, and on a loaded machine it does not sit
    # idle waiting for a pool thread to be scheduled.
    futures = [_pool().submit(kernel, start, stop) for start, stop in chunks[:-1]]
    try:
        kernel(*chunks[-1])
    finally:
        for future in futures:
            future.result()
