"""The multi-view guidance the deformer fits: cameras, RGB, masks and normal maps (the splats stage's views.npz)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from pipeline.errors import InvalidInput
from pipeline.render.cameras import Cameras


@dataclass
class Guidance:
    """``B`` guidance views of one size.

    Attributes:
        cameras: the views' cameras.
        rgb: ``[B, H, W, 3]`` float in [0, 1].
        mask: ``[B, H, W]`` float in [0, 1]: the Gaussians' thresholded opacity (binary, views.npz) or, in the
            self-check's reference views, the guide's sampled alpha (soft).
        normals: ``[B, H, W, 3]`` world-frame unit normals facing the camera (zero off the garment).
    """

    cameras: Cameras
    rgb: torch.Tensor
    mask: torch.Tensor
    normals: torch.Tensor
    depth: torch.Tensor | None = None
    """``[B, H, W]`` camera depth in metres where views.npz has it (0 off the garment); only the self-check reads it."""

    def __len__(self) -> int:
        return len(self.cameras)

    def select(self, index: torch.Tensor) -> "Guidance":
        """The views ``index`` ``[K]``."""
        depth = None if self.depth is None else self.depth[index]
        return Guidance(self.cameras[index], self.rgb[index], self.mask[index], self.normals[index], depth)


def _as_float_image(array: np.ndarray, field: str) -> torch.Tensor:
    if array.dtype == np.bool_:
        return torch.from_numpy(array.astype(np.float32))
    if array.dtype == np.uint8:
        return torch.from_numpy(array.astype(np.float32) / 255.0)
    if not np.issubdtype(array.dtype, np.floating):
        raise InvalidInput(f"views.npz {field}: expected uint8 or float images, got {array.dtype}", field=field)
    return torch.from_numpy(np.ascontiguousarray(array, dtype=np.float32))


def read_views(path: Path) -> Guidance:
    """Read the splats stage's ``views.npz`` (pipeline.splats.views.write_views_npz): ``world_to_cam [B,4,4]``,
    ``intrinsics [B,3,3]``, ``rgb [B,H,W,3]``, ``mask [B,H,W]`` (bool, uint8 or float) and ``normals [B,H,W,3]``
    (world frame, facing the camera, zero off the garment). Other arrays in the file are ignored.
    """
    with np.load(path) as data:
        missing = [k for k in ("world_to_cam", "intrinsics", "rgb", "mask", "normals") if k not in data.files]
        if missing:
            raise InvalidInput(f"views.npz: missing arrays {', '.join(missing)}", field="views.npz")
        rgb = _as_float_image(data["rgb"], "rgb")
        mask = _as_float_image(data["mask"], "mask")
        normals = torch.from_numpy(np.ascontiguousarray(data["normals"], dtype=np.float32))
        world_to_cam = torch.from_numpy(np.ascontiguousarray(data["world_to_cam"], dtype=np.float32))
        intrinsics = torch.from_numpy(np.ascontiguousarray(data["intrinsics"], dtype=np.float32))
        depth = (torch.from_numpy(np.ascontiguousarray(data["depth"], dtype=np.float32)) if "depth" in data.files
                 else None)
    if mask.ndim == 4:
        mask = mask[..., 0]
    b, h, w = mask.shape
    if rgb.shape != (b, h, w, 3) or normals.shape != (b, h, w, 3):
        raise InvalidInput(
            f"views.npz: rgb {list(rgb.shape)} / normals {list(normals.shape)} do not match mask [{b}, {h}, {w}]",
            field="views.npz",
        )
    cameras = Cameras.from_intrinsics(world_to_cam, intrinsics, w, h)
    if depth is not None and depth.shape != (b, h, w):
        depth = None  # a depth map of another size is no depth map of these views
    return Guidance(cameras, rgb, mask, normals, depth)


def resize_guidance(guidance: Guidance, size_px: int) -> Guidance:
    """Area-resample square guidance to ``size_px`` and rescale the intrinsics to match."""
    cams = guidance.cameras
    if cams.height != cams.width:
        raise InvalidInput(f"views: expected square images, got {cams.height}x{cams.width}", field="views.npz")
    if size_px == cams.width:
        return guidance
    scale = size_px / cams.width

    def resample(images: torch.Tensor) -> torch.Tensor:
        chw = images.permute(0, 3, 1, 2)
        mode = "area" if size_px < cams.width else "bilinear"
        return torch.nn.functional.interpolate(chw, size=(size_px, size_px), mode=mode).permute(0, 2, 3, 1)

    normals = resample(guidance.normals)
    normals = normals / normals.norm(dim=-1, keepdim=True).clamp_min(1e-8)
    scaled = Cameras(
        cams.world_to_cam, cams.fx * scale, cams.fy * scale, cams.cx * scale, cams.cy * scale,
        size_px, size_px, cams.near_m, cams.far_m,
    )
    depth = None
    if guidance.depth is not None:  # averaged over covered pixels only: the background's 0 is no depth
        covered = (guidance.depth > 0).float()[..., None]
        weight = resample(covered)[..., 0]
        depth = torch.where(weight > 0.5, resample(guidance.depth[..., None] * covered)[..., 0] / weight.clamp_min(1e-6),
                            0.0)
    return Guidance(scaled, resample(guidance.rgb), resample(guidance.mask[..., None])[..., 0], normals, depth)


def write_views(path: Path, guidance: Guidance) -> None:
    """Write ``guidance`` in the layout :func:`read_views` reads (RGB and masks as uint8, normals float16)."""
    cams = guidance.cameras
    np.savez_compressed(
        path,
        world_to_cam=cams.world_to_cam.numpy().astype(np.float32),
        intrinsics=cams.intrinsics.numpy().astype(np.float32),
        rgb=(guidance.rgb.clamp(0, 1).numpy() * 255 + 0.5).astype(np.uint8),
        mask=(guidance.mask.clamp(0, 1).numpy() * 255 + 0.5).astype(np.uint8),
        normals=guidance.normals.numpy().astype(np.float16),
    )
