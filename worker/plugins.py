"""Which guidance and normals plug-ins this deployment can run: each worker says what it has (its beat), the API
offers and accepts only those.

A model plug-in needs the ``diffusion`` extra (diffusers) and its local model folder on the worker that runs it;
nothing is downloaded. Importable without torch (the API uses it): the folder variables are the pipeline's
(``pipeline.guidance.diffusion.loading``; a test keeps the names equal).
"""

from __future__ import annotations

import functools
import importlib.util
import os
from pathlib import Path

SD_MODEL_DIR_ENV = "GARMENTDREAMER_SD_MODEL_DIR"
MARIGOLD_MODEL_DIR_ENV = "GARMENTDREAMER_MARIGOLD_MODEL_DIR"
EMBEDDED = ("guidance:embedded", "guidance:capture", "normals:embedded")
"""Plug-ins every worker runs (no weights): the embedded guide, the user's capture, the embedded normals."""
MODEL_PLUGINS = {"guidance:diffusion": SD_MODEL_DIR_ENV, "normals:marigold": MARIGOLD_MODEL_DIR_ENV}
"""Plug-in -> the variable naming its model folder."""


def _has_model(folder: str | None) -> bool:
    return bool(folder) and (Path(folder).expanduser() / "model_index.json").is_file()


@functools.lru_cache(maxsize=1)
def _diffusers_installed() -> bool:
    """Whether diffusers is importable here (looked up once: every submit asks, and the import system's search
    was a few percent of a submit's time)."""
    return importlib.util.find_spec("diffusers") is not None


def local_plugins() -> list[str]:
    """The plug-ins this process could run: the embedded ones, and each model one whose folder is here."""
    offered = list(EMBEDDED)
    if _diffusers_installed():
        offered += [name for name, env in MODEL_PLUGINS.items() if _has_model(os.environ.get(env))]
    return offered


def requested(options: dict) -> list[tuple[str, str]]:
    """(request field, plug-in) a job's options ask for, embedded defaults included."""
    return [("options.guidance", f"guidance:{options.get('guidance') or 'embedded'}"),
            ("options.normals", f"normals:{options.get('normals') or 'embedded'}")]
