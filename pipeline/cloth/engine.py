"""Warp set-up for the cloth engine: device, kernel cache under GARMENTDREAMER_CACHE_DIR, a warm-up notice.

Warp compiles newton's kernels the first time they run (about 40-150 s on 2 cores) and keeps them in its kernel
cache; every later process loads them in seconds. The cache lives beside the body cache so one folder holds all
that a machine builds once.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

from pipeline.body.cache import cache_dir

WARM_MARKER = "cloth-kernels-ready"
"""Beside (not in) warp's folder, which warns about any file of its own it does not know."""
COLD_START_NOTICE = "compiling the cloth engine's kernels once (about 2 minutes on 2 cores; cached afterwards)"


def kernel_cache_dir() -> Path:
    return cache_dir() / "warp"


@lru_cache(maxsize=1)
def init_engine() -> str:
    """Initialise warp once per process; returns the device cloth runs on (``cuda`` when present, else ``cpu``)."""
    import warp as wp

    folder = kernel_cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    wp.config.kernel_cache_dir = str(folder)
    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING  # no line per module load
    wp.ScopedTimer.enabled = False  # newton times its set-up with always-printing timers
    wp.init()
    # another library (anny) may have started warp first, with its default cache: point it at ours
    from warp._src.build import init_kernel_cache

    init_kernel_cache(str(folder))
    return "cuda" if wp.is_cuda_available() else "cpu"


def kernels_warm() -> bool:
    """Whether this cache already holds the compiled cloth kernels (a previous simulation finished)."""
    return _marker().is_file()


def announce_cold_start(report: Callable[[str], None]) -> None:
    """Say so before the first simulation on a machine compiles the kernels, instead of a silent pause."""
    if not kernels_warm():
        report(COLD_START_NOTICE)


def _marker() -> Path:
    import warp as wp

    return cache_dir() / f"{WARM_MARKER}-warp-{wp.config.version}"


def mark_warm() -> None:
    _marker().write_text("newton's cloth kernels are compiled in the warp folder beside this file\n")
