"""Render backends by name: ``cpu`` (this package's numba kernels) and ``cuda`` (nvdiffrast + gsplat).

The public render functions take ``backend=None``: then tensors on a CUDA device use ``cuda`` and everything else
``cpu``. Naming ``cuda`` without nvdiffrast/gsplat importable raises ``OptionalDependencyMissing``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import torch

from pipeline.errors import InvalidInput, OptionalDependencyMissing


@dataclass(frozen=True)
class Backend:
    name: str
    is_available: Callable[[], bool]
    requirement: str
    """What to install when the backend is missing (for the error message)."""


def _module_importable(name: str) -> bool:
    try:
        importlib.import_module(name)
    except Exception:  # noqa: BLE001 - a broken CUDA extension raises anything, not just ImportError
        return False
    return True


def _cuda_mesh_available() -> bool:
    return torch.cuda.is_available() and _module_importable("nvdiffrast.torch")


def _cuda_gaussians_available() -> bool:
    return torch.cuda.is_available() and _module_importable("gsplat")


_BACKENDS: dict[str, Backend] = {}


def register_backend(backend: Backend) -> None:
    """Add a backend; a duplicate name is a programming error."""
    if backend.name in _BACKENDS:
        raise RuntimeError(f"render backend {backend.name!r} registered twice")
    _BACKENDS[backend.name] = backend


register_backend(Backend("cpu", lambda: True, ""))
register_backend(Backend("cuda", _cuda_mesh_available, "a CUDA GPU with nvdiffrast (mesh) and gsplat (Gaussians)"))

BACKEND_NAMES = tuple(_BACKENDS)


def resolve_backend(name: str | None, device: torch.device, kind: str = "mesh") -> str:
    """The backend to use: ``name`` if given (checked), else ``cuda`` for CUDA tensors and ``cpu`` otherwise."""
    if name is None:
        name = "cuda" if device.type == "cuda" else "cpu"
    if name not in _BACKENDS:
        raise InvalidInput(f"backend: unknown render backend {name!r}; expected one of {', '.join(_BACKENDS)}",
                           field="backend")
    if name == "cuda":
        available = _cuda_gaussians_available() if kind == "gaussians" else _cuda_mesh_available()
        if not available:
            missing = "gsplat" if kind == "gaussians" else "nvdiffrast"
            raise OptionalDependencyMissing(
                f"backend: 'cuda' needs a CUDA GPU and {missing} importable", field="backend"
            )
    return name
