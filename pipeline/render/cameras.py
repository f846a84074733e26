"""Batched pinhole cameras and the orbit rigs the pipeline renders from.

Convention (one for the whole project, see ``pipeline.render`` docs): world is metres, Y up (glTF). Camera space is
OpenCV's: x right, y down, z forward (the depth of a point in front of the camera is its positive camera z).
Pixel ``(row i, column j)`` covers ``[j, j+1] x [i, i+1]`` in image coordinates, so its centre is ``(j+0.5, i+0.5)``;
``u = fx * x / z + cx``, ``v = fy * y / z + cy``. Clip space (``full_proj``) maps to NDC in ``[-1, 1]`` with
NDC ``y = -1`` at image row 0 and NDC ``z = -1`` at the near plane; this is the layout nvdiffrast rasterizes,
so the same clip coordinates feed both backends.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from pipeline.errors import InvalidInput

# The paper's fine-stage rig (reference code: elevations -36/0/+36 deg x 8 azimuths = 24 views).
PAPER_ELEVATIONS_DEG = (-36.0, 0.0, 36.0)
PAPER_AZIMUTH_COUNT = 8
# Table 1 of the paper evaluates on 36 views around the garment.
EVAL_RING_COUNT = 36
DEFAULT_TARGET = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Cameras:
    """``B`` pinhole cameras sharing one image size.

    Attributes:
        world_to_cam: ``[B, 4, 4]`` rigid transforms, world -> OpenCV camera space.
        fx, fy, cx, cy: ``[B]`` intrinsics in pixels.
        width, height: image size in pixels.
        near_m, far_m: clip planes in metres (camera z).
    """

    world_to_cam: torch.Tensor
    fx: torch.Tensor
    fy: torch.Tensor
    cx: torch.Tensor
    cy: torch.Tensor
    width: int
    height: int
    near_m: float = 0.05
    far_m: float = 100.0

    def __post_init__(self) -> None:
        w2c = self.world_to_cam
        if w2c.ndim != 3 or tuple(w2c.shape[1:]) != (4, 4):
            raise InvalidInput(f"world_to_cam: expected [B, 4, 4], got {list(w2c.shape)}", field="world_to_cam")
        batch = w2c.shape[0]
        for name in ("fx", "fy", "cx", "cy"):
            value = getattr(self, name)
            if value.shape != (batch,):
                raise InvalidInput(f"{name}: expected [{batch}], got {list(value.shape)}", field=name)
        if int(self.width) < 1 or int(self.height) < 1:
            raise InvalidInput(f"size: expected positive width/height, got {self.width}x{self.height}", field="size")
        if not 0.0 < self.near_m < self.far_m:
            raise InvalidInput(f"near_m/far_m: expected 0 < near < far, got {self.near_m}, {self.far_m}", field="near_m")

    @classmethod
    def from_intrinsics(
        cls, world_to_cam: torch.Tensor, intrinsics: torch.Tensor, width: int, height: int, **clip: float
    ) -> "Cameras":
        """Build from ``[B, 4, 4]`` extrinsics and ``[B, 3, 3]`` pinhole matrices ``K``."""
        if intrinsics.ndim != 3 or tuple(intrinsics.shape[1:]) != (3, 3):
            raise InvalidInput(f"intrinsics: expected [B, 3, 3], got {list(intrinsics.shape)}", field="intrinsics")
        return cls(
            world_to_cam=world_to_cam,
            fx=intrinsics[:, 0, 0].clone(),
            fy=intrinsics[:, 1, 1].clone(),
            cx=intrinsics[:, 0, 2].clone(),
            cy=intrinsics[:, 1, 2].clone(),
            width=int(width),
            height=int(height),
            **clip,
        )

    def __len__(self) -> int:
        return int(self.world_to_cam.shape[0])

    def __getitem__(self, index: int | slice | Sequence[int] | torch.Tensor) -> "Cameras":
        """A sub-batch (an int keeps the batch dimension)."""
        if isinstance(index, int):
            index = slice(index, index + 1 if index != -1 else None)
        return Cameras(
            self.world_to_cam[index], self.fx[index], self.fy[index], self.cx[index], self.cy[index],
            self.width, self.height, self.near_m, self.far_m,
        )

    def scaled(self, factor: int) -> "Cameras":
        """The same cameras with ``factor`` times as many pixels per side (supersampling)."""
        return Cameras(
            self.world_to_cam, self.fx * factor, self.fy * factor, self.cx * factor, self.cy * factor,
            self.width * factor, self.height * factor, self.near_m, self.far_m,
        )

    def to(self, device: torch.device | str) -> "Cameras":
        return Cameras(
            self.world_to_cam.to(device), self.fx.to(device), self.fy.to(device), self.cx.to(device),
            self.cy.to(device), self.width, self.height, self.near_m, self.far_m,
        )

    @property
    def device(self) -> torch.device:
        return self.world_to_cam.device

    @property
    def intrinsics(self) -> torch.Tensor:
        """``[B, 3, 3]`` pinhole matrices ``K``."""
        k = torch.zeros(len(self), 3, 3, dtype=self.fx.dtype, device=self.device)
        k[:, 0, 0], k[:, 1, 1], k[:, 0, 2], k[:, 1, 2], k[:, 2, 2] = self.fx, self.fy, self.cx, self.cy, 1.0
        return k

    @property
    def rotations(self) -> torch.Tensor:
        """``[B, 3, 3]`` world -> camera rotations."""
        return self.world_to_cam[:, :3, :3]

    @property
    def centers(self) -> torch.Tensor:
        """``[B, 3]`` camera centres in world metres."""
        rot, trans = self.world_to_cam[:, :3, :3], self.world_to_cam[:, :3, 3]
        return -torch.einsum("bji,bj->bi", rot, trans)

    @property
    def projection(self) -> torch.Tensor:
        """``[B, 4, 4]`` camera -> clip matrices (clip ``w`` = camera z)."""
        n, f = self.near_m, self.far_m
        proj = torch.zeros(len(self), 4, 4, dtype=self.fx.dtype, device=self.device)
        proj[:, 0, 0] = 2.0 * self.fx / self.width
        proj[:, 0, 2] = 2.0 * self.cx / self.width - 1.0
        proj[:, 1, 1] = 2.0 * self.fy / self.height
        proj[:, 1, 2] = 2.0 * self.cy / self.height - 1.0
        proj[:, 2, 2] = (f + n) / (f - n)
        proj[:, 2, 3] = -2.0 * f * n / (f - n)
        proj[:, 3, 2] = 1.0
        return proj

    @property
    def full_proj(self) -> torch.Tensor:
        """``[B, 4, 4]`` world -> clip matrices."""
        return self.projection @ self.world_to_cam

    def world_to_camera_points(self, points_world: torch.Tensor) -> torch.Tensor:
        """``[N, 3]`` or ``[B, N, 3]`` world points -> ``[B, N, 3]`` camera-space points."""
        pts = points_world.expand(len(self), -1, -1) if points_world.ndim == 2 else points_world
        w2c = self.world_to_cam.to(pts.dtype)
        return torch.einsum("bij,bnj->bni", w2c[:, :3, :3], pts) + w2c[:, None, :3, 3]

    def project(self, points_world: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Pixel coordinates ``[B, N, 2]`` (u right, v down) and camera depth ``[B, N]`` in metres."""
        cam = self.world_to_camera_points(points_world)
        z = cam[..., 2]
        fx, fy, cx, cy = (t.to(cam.dtype)[:, None] for t in (self.fx, self.fy, self.cx, self.cy))
        u = fx * cam[..., 0] / z + cx
        v = fy * cam[..., 1] / z + cy
        return torch.stack([u, v], dim=-1), z

    def to_clip(self, points_world: torch.Tensor) -> torch.Tensor:
        """``[N, 3]`` or ``[B, N, 3]`` world points -> ``[B, N, 4]`` clip coordinates."""
        pts = points_world.expand(len(self), -1, -1) if points_world.ndim == 2 else points_world
        homo = torch.cat([pts, torch.ones_like(pts[..., :1])], dim=-1)
        return torch.einsum("bij,bnj->bni", self.full_proj.to(pts.dtype), homo)


def _size_hw(size_px: int | tuple[int, int]) -> tuple[int, int]:
    if isinstance(size_px, int):
        height = width = size_px
    else:
        height, width = (int(s) for s in size_px)
    if height < 1 or width < 1:
        raise InvalidInput(f"size_px: expected a positive int or (height, width), got {size_px!r}", field="size_px")
    return height, width


def look_at(eyes: torch.Tensor, targets: torch.Tensor, up: tuple[float, float, float] = (0.0, 1.0, 0.0)) -> torch.Tensor:
    """``[B, 4, 4]`` world -> camera transforms for cameras at ``eyes [B, 3]`` looking at ``targets [B, 3]``."""
    forward = torch.nn.functional.normalize(targets - eyes, dim=-1)
    world_up = torch.tensor(up, dtype=eyes.dtype, device=eyes.device).expand_as(forward)
    right = torch.cross(forward, world_up, dim=-1)
    # Straight up or down: any horizontal right vector works; take world +x's image.
    degenerate = right.norm(dim=-1) < 1e-6
    if degenerate.any():
        fallback = torch.tensor((0.0, 0.0, -1.0), dtype=eyes.dtype, device=eyes.device).expand_as(forward)
        right = torch.where(degenerate[:, None], torch.cross(forward, fallback, dim=-1), right)
    right = torch.nn.functional.normalize(right, dim=-1)
    down = torch.cross(forward, right, dim=-1)
    rot = torch.stack([right, down, forward], dim=1)
    w2c = torch.eye(4, dtype=eyes.dtype, device=eyes.device).repeat(eyes.shape[0], 1, 1)
    w2c[:, :3, :3] = rot
    w2c[:, :3, 3] = -torch.einsum("bij,bj->bi", rot, eyes)
    return w2c


def orbit_cameras(
    elevations_deg: Sequence[float] | np.ndarray | float,
    azimuths_deg: Sequence[float] | np.ndarray | float,
    distance_m: Sequence[float] | np.ndarray | float,
    fov_deg: Sequence[float] | np.ndarray | float,
    size_px: int | tuple[int, int],
    target: tuple[float, float, float] = DEFAULT_TARGET,
    near_m: float = 0.05,
    far_m: float = 100.0,
) -> Cameras:
    """Cameras on a sphere around ``target``, looking at it, all arguments broadcast to one batch.

    Azimuth 0 puts the camera on the +Z side of the target (the garment's front, glTF); azimuth grows
    counter-clockwise seen from above (towards +X). Positive elevation is above the target looking down.
    ``fov_deg`` is the vertical field of view; pixels are square.
    """
    elev, azim, dist, fov = np.broadcast_arrays(
        np.asarray(elevations_deg, dtype=np.float64), np.asarray(azimuths_deg, dtype=np.float64),
        np.asarray(distance_m, dtype=np.float64), np.asarray(fov_deg, dtype=np.float64),
    )
    elev, azim, dist, fov = (np.atleast_1d(a).ravel() for a in (elev, azim, dist, fov))
    if np.any(dist <= 0):
        raise InvalidInput("distance_m: expected positive metres", field="distance_m")
    if np.any((fov <= 0) | (fov >= 180)):
        raise InvalidInput("fov_deg: expected a vertical field of view in (0, 180) degrees", field="fov_deg")
    height, width = _size_hw(size_px)
    el, az = np.radians(elev), np.radians(azim)
    offsets = np.stack([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)], axis=-1) * dist[:, None]
    tgt = np.broadcast_to(np.asarray(target, dtype=np.float64), offsets.shape)
    eyes = torch.from_numpy(tgt + offsets)
    w2c = look_at(eyes, torch.from_numpy(tgt.copy())).float()
    focal = torch.from_numpy(0.5 * height / np.tan(0.5 * np.radians(fov))).float()
    batch = len(elev)
    return Cameras(
        world_to_cam=w2c,
        fx=focal.clone(),
        fy=focal.clone(),
        cx=torch.full((batch,), width / 2.0),
        cy=torch.full((batch,), height / 2.0),
        width=width,
        height=height,
        near_m=near_m,
        far_m=far_m,
    )


def paper_views(
    distance_m: float, fov_deg: float, size_px: int | tuple[int, int], target: tuple[float, float, float] = DEFAULT_TARGET
) -> Cameras:
    """The paper's 24 views: elevations -36, 0, +36 deg, each with 8 azimuths 45 deg apart (elevation-major)."""
    elev = np.repeat(np.asarray(PAPER_ELEVATIONS_DEG), PAPER_AZIMUTH_COUNT)
    azim = np.tile(np.arange(PAPER_AZIMUTH_COUNT) * (360.0 / PAPER_AZIMUTH_COUNT), len(PAPER_ELEVATIONS_DEG))
    return orbit_cameras(elev, azim, distance_m, fov_deg, size_px, target)


def eval_ring(
    distance_m: float,
    fov_deg: float,
    size_px: int | tuple[int, int],
    target: tuple[float, float, float] = DEFAULT_TARGET,
    elevation_deg: float = 0.0,
    count: int = EVAL_RING_COUNT,
) -> Cameras:
    """``count`` (36) views evenly spaced in azimuth at one elevation, for evaluation and turntables."""
    azim = np.arange(count) * (360.0 / count)
    return orbit_cameras(elevation_deg, azim, distance_m, fov_deg, size_px, target)


def random_views(
    rng: np.random.Generator,
    n: int,
    size_px: int | tuple[int, int],
    elevation_deg: tuple[float, float] = (-22.0, 70.0),
    azimuth_deg: tuple[float, float] = (0.0, 360.0),
    distance_m: tuple[float, float] = (1.5, 4.0),
    fov_deg: tuple[float, float] = (40.0, 70.0),
    target: tuple[float, float, float] = DEFAULT_TARGET,
) -> Cameras:
    """``n`` training views drawn uniformly within the given ranges (defaults: the paper code's 3DGS ranges).

    Elevation is drawn uniformly on the sphere's band (uniform in sin(elevation)) so views do not bunch at the poles.
    """
    if n < 1:
        raise InvalidInput(f"n: expected at least one view, got {n}", field="n")
    for name, (lo, hi) in (("elevation_deg", elevation_deg), ("azimuth_deg", azimuth_deg),
                           ("distance_m", distance_m), ("fov_deg", fov_deg)):
        if not lo <= hi:
            raise InvalidInput(f"{name}: expected (low, high) with low <= high, got ({lo}, {hi})", field=name)
    sin_lo, sin_hi = math.sin(math.radians(elevation_deg[0])), math.sin(math.radians(elevation_deg[1]))
    elev = np.degrees(np.arcsin(rng.uniform(sin_lo, sin_hi, n)))
    azim = rng.uniform(*azimuth_deg, n)
    dist = rng.uniform(*distance_m, n)
    fov = rng.uniform(*fov_deg, n)
    return orbit_cameras(elev, azim, dist, fov, size_px, target)
