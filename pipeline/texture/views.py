"""The views the texture is fitted to and scored on: views.npz, plus fresh renders of gaussians.ply.

The paper fits the NeTF to 40 Gaussian renders; views.npz holds the splats stage's 24, so the rest are rendered
here from gaussians.ply at random angles, and a few more between the training azimuths are held out to score
the baked texture.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from pipeline.deform.guidance import read_views
from pipeline.render.cameras import Cameras, orbit_cameras
from pipeline.render.gaussians import render_gaussians
from pipeline.render.splat_ply import read_splat_ply

MASK_ALPHA = 0.8
"""Alpha at or above which a fresh Gaussian render counts as garment (the splats stage's threshold)."""
BACKGROUND = (1.0, 1.0, 1.0)


@dataclass
class ViewSet:
    """``B`` views: cameras, rgb ``[B, H, W, 3]`` in [0, 1] and mask ``[B, H, W]`` in {0, 1}, and unit normals
    ``[B, H, W, 3]`` (world, facing the camera; zero off the garment) where the views have them: views.npz's and
    fresh renders of gaussians.ply do."""

    cameras: Cameras
    rgb: torch.Tensor
    mask: torch.Tensor
    normals: torch.Tensor | None = None

    def __len__(self) -> int:
        return len(self.cameras)


@dataclass(frozen=True)
class Framing:
    """Where the views.npz cameras stand: their target, distance and vertical field of view."""

    target: tuple[float, float, float]
    distance_m: float
    fov_deg: float
    size_px: int


def look_target(cameras: Cameras) -> np.ndarray:
    """``[3]`` the point nearest every camera's optical axis (least squares): where the rig looks."""
    centres = cameras.centers.double().numpy()
    forward = cameras.rotations[:, 2, :].double().numpy()  # camera +z in world
    projector = np.eye(3)[None] - forward[:, :, None] * forward[:, None, :]
    return np.linalg.lstsq(projector.sum(0), np.einsum("bij,bj->i", projector, centres), rcond=None)[0]


def framing_of(cameras: Cameras, target_m: np.ndarray) -> Framing:
    distance = float((cameras.centers - torch.as_tensor(target_m, dtype=torch.float32)).norm(dim=-1).mean())
    fov = float(np.degrees(2.0 * np.arctan(0.5 * cameras.height / float(cameras.fy.mean()))))
    return Framing(tuple(float(t) for t in target_m), distance, fov, int(cameras.height))


@torch.no_grad()
def render_splat_views(ply_path: Path, cameras: Cameras, chunk: int = 4) -> ViewSet:
    """Render gaussians.ply into ``cameras`` over white; mask where alpha >= ``MASK_ALPHA``."""
    cloud = read_splat_ply(ply_path)
    rgb, alpha, normals = [], [], []
    for start in range(0, len(cameras), chunk):
        index = list(range(start, min(start + chunk, len(cameras))))
        out = render_gaussians(cloud.means, cloud.quats, cloud.scales, cloud.opacities, cloud.sh, cameras[index],
                               BACKGROUND)
        rgb.append(out["rgb"])
        alpha.append(out["alpha"])
        normals.append(torch.nn.functional.normalize(out["normal"], dim=-1, eps=1e-8))
    alpha_all = torch.cat(alpha)
    return ViewSet(cameras, torch.cat(rgb).clamp(0, 1), (alpha_all >= MASK_ALPHA).float(), torch.cat(normals))


def extra_cameras(framing: Framing, count: int, seed: int) -> Cameras:
    """``count`` training cameras at random azimuths and elevations (-40..60 deg) at the views' distance."""
    rng = np.random.default_rng(seed)
    elev = np.degrees(np.arcsin(rng.uniform(np.sin(np.radians(-40.0)), np.sin(np.radians(60.0)), count)))
    return orbit_cameras(elev, rng.uniform(0.0, 360.0, count), framing.distance_m, framing.fov_deg,
                         framing.size_px, framing.target)


def held_out_cameras(framing: Framing, count: int) -> Cameras:
    """``count`` cameras halfway between the 45 deg training azimuths, elevations alternating -18 / +18 deg."""
    azim = 22.5 + np.arange(count) * (360.0 / max(count, 1))
    elev = np.where(np.arange(count) % 2 == 0, 18.0, -18.0)
    return orbit_cameras(elev, azim, framing.distance_m, framing.fov_deg, framing.size_px, framing.target)


def concat(a: ViewSet, b: ViewSet) -> ViewSet:
    cams = Cameras(torch.cat([a.cameras.world_to_cam, b.cameras.world_to_cam]),
                   torch.cat([a.cameras.fx, b.cameras.fx]), torch.cat([a.cameras.fy, b.cameras.fy]),
                   torch.cat([a.cameras.cx, b.cameras.cx]), torch.cat([a.cameras.cy, b.cameras.cy]),
                   a.cameras.width, a.cameras.height, a.cameras.near_m, a.cameras.far_m)
    normals = None if a.normals is None or b.normals is None else torch.cat([a.normals, b.normals])
    return ViewSet(cams, torch.cat([a.rgb, b.rgb]), torch.cat([a.mask, b.mask]), normals)


def training_and_held_out(workdir: Path, train_views: int, held_out: int, seed: int) -> tuple[ViewSet, ViewSet]:
    """Training views (views.npz + renders up to ``train_views``) and ``held_out`` scoring views.

    Without gaussians.ply the scoring views are every k-th view of views.npz, left out of training.
    """
    guidance = read_views(workdir / "views.npz")
    stored = ViewSet(guidance.cameras, guidance.rgb, (guidance.mask > 0.5).float(), guidance.normals)
    ply = workdir / "gaussians.ply"
    if not ply.is_file():
        step = max(len(stored) // max(held_out, 1), 2)
        score = torch.arange(len(stored)) % step == step - 1
        pick = lambda keep: ViewSet(stored.cameras[torch.nonzero(keep).squeeze(1)], stored.rgb[keep],  # noqa: E731
                                    stored.mask[keep], stored.normals[keep])
        return pick(~score), pick(score)
    framing = framing_of(stored.cameras, look_target(stored.cameras))
    train = stored
    if train_views > len(stored):
        train = concat(stored, render_splat_views(ply, extra_cameras(framing, train_views - len(stored), seed)))
    return train, render_splat_views(ply, held_out_cameras(framing, held_out))
