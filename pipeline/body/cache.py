"""Where built bodies and their distance grids are kept between runs (GARMENTDREAMER_CACHE_DIR)."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

CACHE_ENV = "GARMENTDREAMER_CACHE_DIR"
BODY_FORMAT_VERSION = 1
"""Bump when the pose, frame or measurement definitions change, so old cached bodies are rebuilt."""


def cache_dir() -> Path:
    """The cache folder: ``$GARMENTDREAMER_CACHE_DIR``, default ``~/.cache/garmentdreamer``."""
    root = os.environ.get(CACHE_ENV) or str(Path.home() / ".cache" / "garmentdreamer")
    return Path(root).expanduser()


def body_cache_key(shape_token: str, anny_version: str) -> str:
    text = f"body-v{BODY_FORMAT_VERSION}|anny-{anny_version}|{shape_token}"
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def save_npz_atomic(path: Path, **arrays: np.ndarray) -> None:
    """Write an .npz so that a concurrent reader never sees a half-written file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp.npz")
    os.close(fd)
    try:
        np.savez(tmp, **arrays)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
