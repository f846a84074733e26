"""Baking the NeTF into the UV atlas at texel centres, filling the gutters by dilation (paper §3.4)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from pipeline.render.mesh_raster import rasterize
from pipeline.texture.uv import UVMesh


def uv_clip(uvs: np.ndarray) -> torch.Tensor:
    """``[1, V, 4]`` clip coordinates drawing UV space as an image: row 0 is v = 1 (v up, image rows down)."""
    uv = torch.as_tensor(uvs, dtype=torch.float32)
    x = 2.0 * uv[:, 0] - 1.0
    y = 1.0 - 2.0 * uv[:, 1]
    return torch.stack([x, y, torch.zeros_like(x), torch.ones_like(x)], dim=-1)[None]


def texel_raster(mesh: UVMesh, size_px: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each covered texel centre: surface ``points [P, 3]``, flat texel indices ``[P]``, the triangle ``[P]``
    under it and its barycentrics ``[P, 3]`` there."""
    with torch.no_grad():
        raster = rasterize(uv_clip(mesh.uvs), torch.as_tensor(mesh.faces), size_px, size_px)
        verts = torch.as_tensor(mesh.vertices_m, dtype=torch.float64)
        bary = raster.fg_bary.double()
        points = (bary[..., None] * verts[raster.faces[raster.fg_face]]).sum(1)
    return points.numpy(), raster.fg_index.numpy(), raster.fg_face.numpy(), bary.numpy()


def texel_surface_points(mesh: UVMesh, size_px: int) -> tuple[np.ndarray, np.ndarray]:
    """The surface point under each covered texel centre: ``points [P, 3]`` and flat texel indices ``[P]``."""
    points, flat_index, _, _ = texel_raster(mesh, size_px)
    return points, flat_index


def dilate_gutters(image: np.ndarray, filled: np.ndarray, gutter_px: int) -> np.ndarray:
    """Copy into each empty texel within ``gutter_px`` of a chart the colour of its nearest chart texel."""
    from scipy import ndimage

    if filled.all() or not filled.any():
        return image
    distance, (rows, cols) = ndimage.distance_transform_edt(~filled, return_indices=True)
    grow = (~filled) & (distance <= gutter_px)
    out = image.copy()
    out[grow] = image[rows[grow], cols[grow]]
    return out


def bake_texture(
    colour_at: Callable[[np.ndarray], np.ndarray], mesh: UVMesh, size_px: int, gutter_px: int,
    background: tuple[float, float, float] = (0.5, 0.5, 0.5),
) -> tuple[np.ndarray, np.ndarray]:
    """``[S, S, 3]`` float32 texture of ``colour_at(points [P, 3]) -> [P, 3]`` and the ``[S, S]`` chart mask.

    Texels beyond the gutter keep ``background`` (they are never sampled by a bilinear lookup of a chart).
    """
    points, flat_index = texel_surface_points(mesh, size_px)
    image = np.empty((size_px * size_px, 3), dtype=np.float32)
    image[:] = background
    image[flat_index] = colour_at(points)
    filled = np.zeros(size_px * size_px, dtype=bool)
    filled[flat_index] = True
    image = image.reshape(size_px, size_px, 3)
    filled = filled.reshape(size_px, size_px)
    return dilate_gutters(image, filled, gutter_px), filled


def sample_texture(image: torch.Tensor, uvs: torch.Tensor) -> torch.Tensor:
    """Bilinear lookup of ``image [H, W, C]`` at ``uvs [N, 2]`` (v up; texel centres at (j + 0.5) / W)."""
    grid = torch.stack([2.0 * uvs[:, 0] - 1.0, 1.0 - 2.0 * uvs[:, 1]], dim=-1).to(image.dtype)
    chw = image.permute(2, 0, 1)[None]
    out = torch.nn.functional.grid_sample(chw, grid[None, None], mode="bilinear", padding_mode="border",
                                          align_corners=False)
    return out[0, :, 0].T
