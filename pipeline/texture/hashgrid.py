"""Multi-resolution hash-grid encoding of 3D points (instant-ngp; the NeTF of paper §3.4 encodes with it).

``hash_encode`` runs the numba kernels on CPU (hand-written backward into the table; points get no gradient,
since the texture stage never moves the surface), tiny-cuda-nn on CUDA when it is installed, and
``hash_encode_reference`` is its pure-torch twin that tests compare against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from pipeline.errors import InvalidInput, OptionalDependencyMissing
from pipeline.render._threads import run_chunks
from pipeline.texture import _hash_kernels


@dataclass(frozen=True)
class GridLayout:
    """Per-level grid resolutions and whether each level is stored densely (its corners fit the table)."""

    resolutions: np.ndarray
    """``[L]`` int64 cells per side of each level."""
    dense: np.ndarray
    """``[L]`` bool: level indexed directly (``(res + 1)^3 <= T``) instead of hashed."""
    table_size: int
    features: int

    @property
    def levels(self) -> int:
        return int(len(self.resolutions))

    @property
    def out_dim(self) -> int:
        return self.levels * self.features


def grid_layout(levels: int, features: int, log2_table: int, base_res: int, max_res: int) -> GridLayout:
    """Geometric resolutions ``base_res -> max_res`` over ``levels`` (instant-ngp's growth factor b)."""
    for name, value, low in (("levels", levels, 1), ("features", features, 1), ("log2_table", log2_table, 4),
                             ("base_res", base_res, 1)):
        if int(value) < low:
            raise InvalidInput(f"{name}: expected an integer >= {low}, got {value!r}", field=name)
    if max_res < base_res:
        raise InvalidInput(f"max_res: expected >= base_res ({base_res}), got {max_res}", field="max_res")
    growth = math.exp((math.log(max_res) - math.log(base_res)) / max(levels - 1, 1))
    resolutions = np.array([int(math.floor(base_res * growth**level + 1e-6)) for level in range(levels)], np.int64)
    table_size = 1 << int(log2_table)
    dense = (resolutions + 1) ** 3 <= table_size
    return GridLayout(resolutions, dense, table_size, int(features))


def init_table(layout: GridLayout, generator: torch.Generator | None = None) -> torch.Tensor:
    """``[L, T, F]`` float32 table, uniform in +/-1e-4 (instant-ngp's initialisation)."""
    table = torch.empty(layout.levels, layout.table_size, layout.features)
    return table.uniform_(-1e-4, 1e-4, generator=generator)


def _check_points(points: torch.Tensor) -> None:
    if points.ndim != 2 or points.shape[1] != 3 or not points.dtype.is_floating_point:
        raise InvalidInput(f"points: expected a float [N, 3] tensor in [0, 1], got {points.dtype} "
                           f"{list(points.shape)}", field="points")


def _check_table(table: torch.Tensor, layout: GridLayout) -> None:
    expected = (layout.levels, layout.table_size, layout.features)
    if tuple(table.shape) != expected:
        raise InvalidInput(f"table: expected {list(expected)}, got {list(table.shape)}", field="table")


class _HashEncode(torch.autograd.Function):
    @staticmethod
    def forward(ctx, points: torch.Tensor, table: torch.Tensor, layout: GridLayout) -> torch.Tensor:
        points_np = np.ascontiguousarray(points.detach().cpu().numpy(), dtype=np.float32)
        table_np = table.detach().contiguous().numpy()
        out = np.empty((len(points_np), layout.out_dim), dtype=np.float32)
        run_chunks(lambda a, b: _hash_kernels.encode_forward(points_np, table_np, layout.resolutions,
                                                             layout.dense, out, a, b), len(points_np), 4096)
        ctx.points_np, ctx.layout = points_np, layout
        return torch.from_numpy(out)

    @staticmethod
    def backward(ctx, grad_out: torch.Tensor):
        layout: GridLayout = ctx.layout
        grad_np = np.ascontiguousarray(grad_out.detach().numpy(), dtype=np.float32)
        grad_table = np.zeros((layout.levels, layout.table_size, layout.features), dtype=np.float32)
        run_chunks(lambda a, b: _hash_kernels.encode_backward(ctx.points_np, grad_np, layout.resolutions,
                                                              layout.dense, grad_table, a, b), layout.levels)
        return None, torch.from_numpy(grad_table), None


def hash_encode(points: torch.Tensor, table: torch.Tensor, layout: GridLayout) -> torch.Tensor:
    """Encode points ``[N, 3]`` (in [0, 1]) with a CPU ``table [L, T, F]``: ``[N, L * F]`` features.

    Differentiable w.r.t. ``table`` only. On CUDA the encoding is tiny-cuda-nn's, which keeps its own
    parameters: see ``TcnnHashGrid``.
    """
    _check_points(points)
    _check_table(table, layout)
    if table.device.type != "cpu":
        raise InvalidInput("table: the numba encoding runs on CPU tensors; use TcnnHashGrid on CUDA", field="table")
    return _HashEncode.apply(points, table, layout)


def _corner_indices_reference(corners: torch.Tensor, res: int, dense: bool, table_size: int) -> torch.Tensor:
    x, y, z = corners.unbind(-1)
    if dense:
        return x + (res + 1) * (y + (res + 1) * z)
    return (x ^ (y * _hash_kernels.PRIME_Y) ^ (z * _hash_kernels.PRIME_Z)) & (table_size - 1)


def hash_encode_reference(points: torch.Tensor, table: torch.Tensor, layout: GridLayout) -> torch.Tensor:
    """Pure-torch twin of ``hash_encode`` (same layout, indices and trilinear weights), autograd throughout."""
    _check_points(points)
    _check_table(table, layout)
    offsets = torch.tensor([[c & 1, (c >> 1) & 1, (c >> 2) & 1] for c in range(8)], dtype=torch.int64)
    features = []
    for level in range(layout.levels):
        res = int(layout.resolutions[level])
        scaled = points.double() * res  # the kernels locate points in float64 too
        base = scaled.detach().floor().long().clamp(0, res - 1)
        frac = scaled - base.to(scaled.dtype)  # [N, 3]
        corners = base[:, None, :] + offsets[None]  # [N, 8, 3]
        weights = torch.where(offsets[None].bool(), frac[:, None, :], 1.0 - frac[:, None, :]).prod(-1)
        weights = weights.to(table.dtype)  # [N, 8]
        index = _corner_indices_reference(corners, res, bool(layout.dense[level]), layout.table_size)
        features.append((weights[..., None] * table[level][index]).sum(1))
    return torch.cat(features, dim=-1)


class TcnnHashGrid(torch.nn.Module):
    """tiny-cuda-nn's hash grid with the same layout, for CUDA machines (its table is its own parameter)."""

    def __init__(self, layout: GridLayout) -> None:
        super().__init__()
        try:
            import tinycudann as tcnn
        except ImportError as exc:
            raise OptionalDependencyMissing(f"the CUDA texture field needs tiny-cuda-nn: {exc}",
                                            field="backend") from None
        levels = layout.levels
        growth = float((layout.resolutions[-1] / layout.resolutions[0]) ** (1.0 / max(levels - 1, 1)))
        self.encoding = tcnn.Encoding(3, {
            "otype": "HashGrid", "n_levels": levels, "n_features_per_level": layout.features,
            "log2_hashmap_size": int(math.log2(layout.table_size)),
            "base_resolution": int(layout.resolutions[0]), "per_level_scale": growth,
        })

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        return self.encoding(points.contiguous()).float()
