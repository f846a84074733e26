"""The optimised Gaussians: raw parameters (log scales, logit opacities), their activations, and initialisation
from the template surface."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import trimesh

from pipeline.geometry.normals import tangent_frame

PARAM_NAMES = ("means", "log_scales", "quats", "opacity_logits", "colors")


@dataclass
class GaussianSet:
    """``N`` Gaussians as leaf tensors the optimiser updates.

    Attributes:
        means: ``[N, 3]`` centres in metres.
        log_scales: ``[N, 3]`` log standard deviations (metres) along the Gaussian's axes.
        quats: ``[N, 4]`` w-x-y-z rotations (not necessarily unit).
        opacity_logits: ``[N]`` logit of the opacity.
        colors: ``[N, 3]`` RGB in [0, 1] (SH degree 0, kept in range after each step).
    """

    means: torch.Tensor
    log_scales: torch.Tensor
    quats: torch.Tensor
    opacity_logits: torch.Tensor
    colors: torch.Tensor

    def __len__(self) -> int:
        return int(self.means.shape[0])

    @property
    def scales(self) -> torch.Tensor:
        return self.log_scales.exp()

    @property
    def opacities(self) -> torch.Tensor:
        return torch.sigmoid(self.opacity_logits)

    def tensors(self) -> dict[str, torch.Tensor]:
        return {name: getattr(self, name) for name in PARAM_NAMES}

    def replace(self, tensors: dict[str, torch.Tensor]) -> None:
        for name in PARAM_NAMES:
            setattr(self, name, tensors[name])

    def detached(self) -> "GaussianSet":
        return GaussianSet(**{name: t.detach().clone() for name, t in self.tensors().items()})


def _frames_from_normals(normals: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``[N, 3, 3]`` rotation matrices whose third column is the normal and first a random tangent."""
    t1, t2 = tangent_frame(normals)
    angle = rng.uniform(0, 2 * np.pi, len(normals))[:, None]
    a, b = np.cos(angle) * t1 + np.sin(angle) * t2, -np.sin(angle) * t1 + np.cos(angle) * t2
    return np.stack([a, b, normals], axis=2)


def rotmat_to_quat(rot: np.ndarray) -> np.ndarray:
    """``[N, 3, 3]`` rotation matrices -> ``[N, 4]`` unit w-x-y-z quaternions."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(rot).as_quat()
    return np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)


def sample_template(
    vertices: np.ndarray, faces: np.ndarray, count: int, seed: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """``count`` area-uniform surface points ``[N, 3]``, their face normals ``[N, 3]`` and the mean spacing (m)."""
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    points, face_ids = trimesh.sample.sample_surface_even(mesh, count, seed=seed)
    if len(points) < 0.8 * count:  # even sampling rejects too many on coarse meshes: top up uniformly
        extra, extra_faces = trimesh.sample.sample_surface(mesh, count - len(points), seed=seed + 1)
        points, face_ids = np.concatenate([points, extra]), np.concatenate([face_ids, extra_faces])
    spacing = float(np.sqrt(mesh.area / len(points)))
    return np.asarray(points), np.asarray(mesh.face_normals[face_ids]), spacing


def init_from_template(
    vertices: np.ndarray,
    faces: np.ndarray,
    count: int,
    jitter_m: float,
    seed: int,
    colors_rgb: np.ndarray | None = None,
    opacity: float = 0.9,
) -> tuple[GaussianSet, np.ndarray, np.ndarray, float]:
    """Flat Gaussians on the template surface: discs along it (about the sample spacing wide), thin along the normal.

    Returns the set, the points and normals it was sampled from, and the mean sample spacing in metres.
    """
    rng = np.random.default_rng(seed)
    points, normals, spacing = sample_template(vertices, faces, count, seed)
    offsets = rng.normal(0.0, jitter_m, (len(points), 1)) * normals
    rot = _frames_from_normals(normals, rng)
    # Discs about half the sample spacing wide overlap into a closed, still sharp surface.
    scales = np.tile(np.array([[0.6 * spacing, 0.6 * spacing, 0.1 * spacing]]), (len(points), 1))
    colors = np.full((len(points), 3), 0.5) + rng.normal(0, 0.05, (len(points), 3)) if colors_rgb is None else colors_rgb
    gaussians = GaussianSet(
        means=torch.tensor(points + offsets, dtype=torch.float32),
        log_scales=torch.tensor(np.log(scales), dtype=torch.float32),
        quats=torch.tensor(rotmat_to_quat(rot), dtype=torch.float32),
        opacity_logits=torch.full((len(points),), float(np.log(opacity / (1 - opacity)))),
        colors=torch.tensor(np.clip(colors, 0, 1), dtype=torch.float32),
    )
    return gaussians, points + offsets, normals, spacing
