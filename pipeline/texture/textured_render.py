"""Rendering the baked result: the UV mesh with its texture, from any cameras (scores and the turntable)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from PIL import Image

from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import interpolate, rasterize
from pipeline.texture.bake import sample_texture
from pipeline.texture.uv import UVMesh


@torch.no_grad()
def render_textured(mesh: UVMesh, texture: np.ndarray, cameras: Cameras,
                    background: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> tuple[torch.Tensor, torch.Tensor]:
    """Unlit base colour ``[B, H, W, 3]`` over ``background`` and the hard coverage ``[B, H, W]``.

    ``texture`` is ``[S, S, 3]`` float in [0, 1] (row 0 at v = 1).
    """
    verts = torch.as_tensor(mesh.vertices_m, dtype=torch.float32)
    raster = rasterize(verts, torch.as_tensor(mesh.faces), cameras=cameras)
    uv = interpolate(torch.as_tensor(mesh.uvs, dtype=torch.float32), raster)
    b, h, w = raster.shape
    flat_uv = uv.reshape(-1, 2)[raster.fg_index]
    colours = sample_texture(torch.as_tensor(texture, dtype=torch.float32), flat_uv)
    image = torch.tensor(background, dtype=torch.float32).repeat(b * h * w, 1)
    image[raster.fg_index] = colours
    return image.reshape(b, h, w, 3), raster.coverage


def write_turntable(path: Path, frames: torch.Tensor, seconds_per_turn: float = 4.0) -> int:
    """Frames ``[N, H, W, 3]`` in [0, 1] as a looping animated WebP; returns its size in bytes."""
    images = [Image.fromarray((f.clamp(0, 1).numpy() * 255 + 0.5).astype(np.uint8)) for f in frames]
    duration_ms = int(round(1000 * seconds_per_turn / max(len(images), 1)))
    images[0].save(path, format="WEBP", save_all=True, append_images=images[1:], duration=duration_ms, loop=0,
                   quality=85, method=4)
    return path.stat().st_size
