"""Load diffusers pipelines from a local folder only: no hub, no download, a clear error when the folder is wrong."""

from __future__ import annotations

import contextlib
import importlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import torch

from pipeline.errors import InvalidInput, OptionalDependencyMissing

MODEL_DIR_ENV = "GARMENTDREAMER_SD_MODEL_DIR"
"""Settings fallback for the Stable Diffusion folder when the job names none."""
NORMALS_MODEL_DIR_ENV = "GARMENTDREAMER_MARIGOLD_MODEL_DIR"
"""Settings fallback for the Marigold normals folder."""
_OFFLINE_VARS = ("HF_HUB_OFFLINE", "TRANSFORMERS_OFFLINE", "DIFFUSERS_OFFLINE")
DEVICE_AUTO = "auto"
"""A model option's default device: CUDA when torch sees a GPU, else the CPU (and the preset's CPU budget)."""


def resolve_device(requested: str, field_name: str) -> str:
    """``auto`` -> ``cuda`` when torch sees a CUDA device, else ``cpu``; ``cpu`` / ``cuda[:N]`` are checked."""
    name = str(requested).strip().lower()
    if name == DEVICE_AUTO:
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name != "cpu" and not (name == "cuda" or name.startswith("cuda:")):
        raise InvalidInput(f"{field_name}: expected auto, cpu or cuda[:N], got {requested!r}", field=field_name)
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise InvalidInput(f"{field_name}: {requested!r} asked for, but torch sees no CUDA device here; expected auto "
                           f"or cpu", field=field_name)
    return name


@contextlib.contextmanager
def hub_offline() -> Iterator[None]:
    """Force the Hugging Face libraries offline while loading, whatever the process environment says."""
    saved = {name: os.environ.get(name) for name in _OFFLINE_VARS}
    os.environ.update({name: "1" for name in _OFFLINE_VARS})
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def import_diffusers() -> Any:
    """The diffusers module, or an ``OptionalDependencyMissing`` that says which extra to install."""
    try:
        return importlib.import_module("diffusers")
    except ImportError as exc:
        raise OptionalDependencyMissing(
            f"diffusion guidance needs diffusers and transformers (pip install 'garmentdreamer[diffusion]'): {exc}",
            field="guidance",
        ) from None


def resolve_model_dir(model_dir: str | None, field_name: str, env_var: str) -> Path:
    """The local pipeline folder: the job's option, else the settings variable; must hold ``model_index.json``."""
    chosen = model_dir or os.environ.get(env_var)
    if not chosen:
        raise InvalidInput(
            f"{field_name}: expected a local diffusers model folder (or set {env_var}); none given", field=field_name
        )
    path = Path(chosen).expanduser()
    if not (path / "model_index.json").is_file():
        raise InvalidInput(
            f"{field_name}: expected a diffusers pipeline folder with model_index.json, got {str(path)!r}",
            field=field_name,
        )
    return path


def load_pipeline(
    pipeline_class_name: str,
    model_dir: Path,
    device: str = "cpu",
    dtype: torch.dtype = torch.float32,
    **kwargs: Any,
) -> Any:
    """``diffusers.<pipeline_class_name>.from_pretrained`` on a local folder, frozen, in eval mode, on ``device``."""
    diffusers = import_diffusers()
    pipeline_cls = getattr(diffusers, pipeline_class_name)
    with hub_offline():
        pipe = pipeline_cls.from_pretrained(str(model_dir), local_files_only=True, dtype=dtype, **kwargs)
    pipe = pipe.to(device)
    for name in ("unet", "vae", "text_encoder"):
        module = getattr(pipe, name, None)
        if module is not None:
            module.requires_grad_(False)
            module.eval()
    if hasattr(pipe, "set_progress_bar_config"):
        pipe.set_progress_bar_config(disable=True)
    return pipe


def load_stable_diffusion(model_dir: str | None, device: str = "cpu", dtype: torch.dtype = torch.float32) -> Any:
    """A frozen StableDiffusionPipeline from a local folder (``model_dir`` or ``$GARMENTDREAMER_SD_MODEL_DIR``)."""
    path = resolve_model_dir(model_dir, "guidance.model_dir", MODEL_DIR_ENV)
    return load_pipeline(
        "StableDiffusionPipeline", path, device, dtype, safety_checker=None, requires_safety_checker=False
    )
