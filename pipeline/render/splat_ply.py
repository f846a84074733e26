"""Gaussians <-> the standard 3DGS PLY layout, so files open in common splat viewers.

One ``vertex`` element of float32 properties, in this order: ``x y z``, ``nx ny nz`` (zeros), ``f_dc_0..2``
(SH degree 0), ``f_rest_*`` (higher SH bands, channel-major: all red coefficients, then green, then blue),
``opacity`` (logit), ``scale_0..2`` (log of the linear standard deviations), ``rot_0..3`` (quaternion w x y z).
In memory a ``SplatCloud`` holds the activated values the renderer takes (linear scales, opacity in 0..1).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from pipeline.errors import InvalidInput

_OPACITY_EPS = 1e-6


@dataclass(frozen=True)
class SplatCloud:
    """``N`` Gaussians as ``render_gaussians`` takes them.

    Attributes:
        means: ``[N, 3]`` metres; quats: ``[N, 4]`` w-x-y-z; scales: ``[N, 3]`` linear metres;
        opacities: ``[N]`` in (0, 1); sh: ``[N, K, 3]`` SH coefficients, K = 1, 4, 9 or 16.
    """

    means: torch.Tensor
    quats: torch.Tensor
    scales: torch.Tensor
    opacities: torch.Tensor
    sh: torch.Tensor

    def __len__(self) -> int:
        return int(self.means.shape[0])


def _property_names(n_coeffs: int) -> list[str]:
    rest = [f"f_rest_{i}" for i in range(3 * (n_coeffs - 1))]
    return (["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"] + rest
            + ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"])


def write_splat_ply(path: str | Path, cloud: SplatCloud) -> None:
    """Write ``cloud`` as a binary little-endian 3DGS PLY."""
    from plyfile import PlyData, PlyElement

    n, n_coeffs = len(cloud), int(cloud.sh.shape[1])
    if cloud.sh.shape != (n, n_coeffs, 3) or n_coeffs not in (1, 4, 9, 16):
        raise InvalidInput(f"sh: expected [{n}, K, 3] with K in 1, 4, 9, 16, got {list(cloud.sh.shape)}", field="sh")
    sh = cloud.sh.detach().cpu().double().numpy()
    opacity = cloud.opacities.detach().cpu().double().numpy().clip(_OPACITY_EPS, 1 - _OPACITY_EPS)
    columns = np.concatenate([
        cloud.means.detach().cpu().double().numpy(),
        np.zeros((n, 3)),
        sh[:, 0, :],
        sh[:, 1:, :].transpose(0, 2, 1).reshape(n, 3 * (n_coeffs - 1)),
        np.log(opacity / (1 - opacity))[:, None],
        np.log(cloud.scales.detach().cpu().double().numpy()),
        cloud.quats.detach().cpu().double().numpy(),
    ], axis=1).astype(np.float32)
    names = _property_names(n_coeffs)
    records = np.empty(n, dtype=[(name, "<f4") for name in names])
    for i, name in enumerate(names):
        records[name] = columns[:, i]
    PlyData([PlyElement.describe(records, "vertex")], text=False, byte_order="<").write(str(path))


def read_splat_ply(path: str | Path, field: str = "gaussians.ply") -> SplatCloud:
    """Read a 3DGS PLY (any property order, float or double) into activated tensors.

    ``field`` names the input in errors (``gaussians.ply`` for the stage's own file, ``capture`` for an upload).
    """
    from plyfile import PlyData, PlyParseError

    try:
        data = PlyData.read(str(path))
        vertex = data["vertex"]
    except (OSError, KeyError, ValueError, TypeError, IndexError, PlyParseError) as exc:
        raise InvalidInput(f"{field}: not a readable PLY with a vertex element ({exc})", field=field) from exc
    present = set(vertex.data.dtype.names or ())
    needed = ["x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2",
              "rot_0", "rot_1", "rot_2", "rot_3"]
    missing = [name for name in needed if name not in present]
    if missing:
        raise InvalidInput(f"{field}: missing 3DGS properties {missing}", field=field)
    n_rest = sum(1 for name in present if name.startswith("f_rest_"))
    n_coeffs = 1 + n_rest // 3
    if n_rest % 3 or n_coeffs not in (1, 4, 9, 16):
        raise InvalidInput(f"{field}: {n_rest} f_rest properties is not a full SH degree 1-3", field=field)

    def column(*names: str) -> np.ndarray:
        return np.stack([np.asarray(vertex[name], dtype=np.float64) for name in names], axis=1)

    n = len(vertex.data)
    dc = column("f_dc_0", "f_dc_1", "f_dc_2")[:, None, :]
    rest = column(*[f"f_rest_{i}" for i in range(n_rest)]).reshape(n, 3, n_coeffs - 1).transpose(0, 2, 1) \
        if n_rest else np.zeros((n, 0, 3))

    def tensor(values: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(values, dtype=np.float32))

    return SplatCloud(
        means=tensor(column("x", "y", "z")),
        quats=tensor(column("rot_0", "rot_1", "rot_2", "rot_3")),
        scales=tensor(np.exp(column("scale_0", "scale_1", "scale_2"))),
        opacities=tensor(1.0 / (1.0 + np.exp(-column("opacity")[:, 0]))),
        sh=tensor(np.concatenate([dc, rest], axis=1)),
    )
