"""Sewn garments kept between jobs: the same design, seed, preset and body sew the same garment (the cloth engine
runs on one CPU thread, deterministically), so a second job of a prompt and seed, one re-run with other texture or
drape options, or a stage retried after its worker died takes the garment sewn before instead of 15-60 s of cloth
simulation. Entries live in ``$GARMENTDREAMER_CACHE_DIR/sewn`` and are keyed on everything the sewing reads,
including the pipeline's own source, so a changed pattern library never serves a garment it would not sew. Entries
are pickles: the folder is trusted as the cloth engine's compiled kernels beside it are (same owner, not shared)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pickle
import tempfile
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING

from pipeline.body.cache import cache_dir

if TYPE_CHECKING:
    from pipeline.template.sewn import SewnTemplate

FOLDER_ENV = "GARMENTDREAMER_SEW_CACHE_DIR"
"""Where the garments are kept (default ``$GARMENTDREAMER_CACHE_DIR/sewn``); the test suite gives each run its own."""
ENTRIES_ENV = "GARMENTDREAMER_SEW_CACHE_ENTRIES"
DEFAULT_ENTRIES = 500
"""Garments kept (0.5-3 MB each); the least recently used go first. ``0`` turns the cache off."""
FORMAT_VERSION = 1
"""Bump when SewnTemplate's fields change meaning without the pipeline's source changing (it always does today)."""
ENGINE_PACKAGES = ("warp-lang", "newton", "numpy", "anny")


def sew_cache_folder() -> Path:
    own = os.environ.get(FOLDER_ENV)
    return Path(own).expanduser() if own else cache_dir() / "sewn"


def max_entries() -> int:
    text = os.environ.get(ENTRIES_ENV, str(DEFAULT_ENTRIES))
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"{ENTRIES_ENV}: expected a whole number >= 0 of garments to keep, got {text!r}") from None
    if value < 0:
        raise ValueError(f"{ENTRIES_ENV}: expected a whole number >= 0 of garments to keep, got {value}")
    return value


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """sha256 of every source file of the pipeline package and the versions of the packages the sewing runs on."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(f"v{FORMAT_VERSION}".encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    for name in ENGINE_PACKAGES:
        try:
            digest.update(f"{name}={metadata.version(name)}".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{name}=absent".encode())
    return digest.hexdigest()


def sew_key(design: dict, spec: dict, seed: int, config, sew_config, body_key: str) -> str:
    """The entry's name: everything sew_template's result depends on."""
    text = json.dumps({"design": design, "spec": spec, "seed": seed, "config": dataclasses.asdict(config),
                       "sew": dataclasses.asdict(sew_config), "body": body_key, "code": code_fingerprint()},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def load_sewn(key: str) -> "SewnTemplate | None":
    """The garment sewn under ``key`` before, or None (never sewn, cache off, or an unreadable entry)."""
    if max_entries() == 0:
        return None
    path = sew_cache_folder() / f"{key}.pickle"
    try:
        with path.open("rb") as handle:
            template = pickle.load(handle)
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ImportError, TypeError):
        return None
    try:
        os.utime(path)  # recently used: kept longest
    except OSError:
        pass
    return template


def store_sewn(key: str, template: "SewnTemplate") -> None:
    """Keep ``template`` under ``key`` (written whole or not at all: a concurrent reader never sees half an
    entry), then drop the least recently used entries past the limit. A cache that cannot be written costs the
    next job its sewing time, not this job its garment."""
    limit = max_entries()
    if limit == 0:
        return
    folder = sew_cache_folder()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=key, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as handle:
                pickle.dump(template, handle, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, folder / f"{key}.pickle")
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        _prune(folder, limit)
    except OSError:
        return


def _prune(folder: Path, limit: int) -> None:
    entries = []
    for path in folder.glob("*.pickle"):
        try:
            entries.append((path.stat().st_mtime, path))
        except OSError:
            continue  # removed by another process's prune
    entries.sort(reverse=True)
    for _, path in entries[limit:]:
        path.unlink(missing_ok=True)
