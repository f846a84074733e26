"""The stage's products: the 24 output views (RGB, masks, normals), their scores and the files they go in."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from PIL import Image

from pipeline.render.cameras import PAPER_AZIMUTH_COUNT, PAPER_ELEVATIONS_DEG, Cameras
from pipeline.render.gaussians import render_gaussians
from pipeline.splats.gaussians import GaussianSet


@torch.no_grad()
def render_views(
    gaussians: GaussianSet, cameras: Cameras, background: tuple[float, float, float], chunk: int = 4,
    rasterize_mode: str = "antialiased",
) -> dict[str, torch.Tensor]:
    """RGB ``[B, H, W, 3]``, alpha ``[B, H, W]``, depth and normal of every camera, a few views at a time."""
    parts: dict[str, list[torch.Tensor]] = {}
    for start in range(0, len(cameras), chunk):
        out = render_gaussians(gaussians.means, gaussians.quats, gaussians.scales, gaussians.opacities,
                               gaussians.colors, cameras[list(range(start, min(start + chunk, len(cameras))))],
                               background, rasterize_mode=rasterize_mode)
        for key, value in out.items():
            parts.setdefault(key, []).append(value.detach())
    return {key: torch.cat(values) for key, values in parts.items()}


def psnr_db(image: torch.Tensor, reference: torch.Tensor) -> float:
    """Peak signal-to-noise ratio of images in [0, 1] over all pixels and channels."""
    mse = float(((image.float() - reference.float()) ** 2).mean())
    return float("inf") if mse == 0 else 10.0 * float(np.log10(1.0 / mse))


def mask_iou(mask: torch.Tensor, reference: torch.Tensor) -> float:
    """Intersection over union of two boolean masks (1 when both are empty)."""
    union = int((mask | reference).sum())
    return 1.0 if union == 0 else int((mask & reference).sum()) / union


def paper_view_angles() -> tuple[np.ndarray, np.ndarray]:
    """Elevation and azimuth (degrees) of the 24 views, in ``paper_views`` order."""
    elev = np.repeat(np.asarray(PAPER_ELEVATIONS_DEG), PAPER_AZIMUTH_COUNT)
    azim = np.tile(np.arange(PAPER_AZIMUTH_COUNT) * (360.0 / PAPER_AZIMUTH_COUNT), len(PAPER_ELEVATIONS_DEG))
    return elev, azim


def write_views_npz(
    path: Path, cameras: Cameras, rgb: torch.Tensor, alpha: torch.Tensor, mask_threshold: float,
    normals: torch.Tensor, depth: torch.Tensor | None = None,
) -> None:
    """views.npz: cameras (``world_to_cam [B, 4, 4]``, ``intrinsics [B, 3, 3]``, ``image_size`` (H, W)), ``rgb``
    uint8 ``[B, H, W, 3]``, ``alpha`` float32 ``[B, H, W]``, ``mask`` bool (alpha >= ``mask_threshold``),
    ``normals`` float16 ``[B, H, W, 3]`` (world, unit, zero off the garment), ``elevation_deg``/``azimuth_deg``; and ``depth`` float32 ``[B, H, W]`` (camera depth, metres) when given."""
    elev, azim = paper_view_angles() if len(cameras) == 24 else (np.zeros(len(cameras)), np.zeros(len(cameras)))
    np.savez_compressed(
        path,
        world_to_cam=cameras.world_to_cam.numpy().astype(np.float32),
        intrinsics=cameras.intrinsics.numpy().astype(np.float32),
        image_size=np.array([cameras.height, cameras.width], dtype=np.int32),
        rgb=np.round(rgb.clamp(0, 1).numpy() * 255).astype(np.uint8),
        alpha=alpha.numpy().astype(np.float32),
        mask=(alpha >= mask_threshold).numpy(),
        mask_threshold=np.float32(mask_threshold),
        normals=normals.numpy().astype(np.float16),
        elevation_deg=elev.astype(np.float32),
        azimuth_deg=azim.astype(np.float32),
        **({} if depth is None else {"depth": depth.numpy().astype(np.float32)}),
    )


def write_grid_png(path: Path, images: np.ndarray, columns: int) -> None:
    """Tile ``[B, H, W, 3]`` images in [0, 1] into one PNG, ``columns`` per row."""
    b, h, w, _ = images.shape
    rows = -(-b // columns)
    grid = np.ones((rows * h, columns * w, 3))
    for i, img in enumerate(images):
        r, c = divmod(i, columns)
        grid[r * h:(r + 1) * h, c * w:(c + 1) * w] = img
    Image.fromarray(np.round(np.clip(grid, 0, 1) * 255).astype(np.uint8)).save(path)
