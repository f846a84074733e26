"""Posing the anny body: linear blend skinning through anny's own skeleton, many frames at once.

Poses are per-bone rotation vectors (radians) in anny's ``local-ref`` parameterisation: each bone turns about its
head, around axes aligned with anny's world (X to the body's left, Y to its back, Z up). They are applied on top of
the dressing pose that ``load_body`` uses (straight elbows, legs spread a little), so the all-zero pose gives exactly
``load_body(shape).vertices``. Outputs are in the product's body frame (metres, Y up, feet on y = 0 in the dressing
pose, facing +Z).

For contact, a coarser body is enough: ``SkinnedProxy`` decimates the rest mesh once and carries each proxy vertex
as a fixed barycentric point of the full mesh, so every posed full mesh gives its posed proxy.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from pipeline.body.anny_build import ANNY_TO_OURS, _dressing_pose
from pipeline.body.shape import BodyShape
from pipeline.errors import InvalidInput


@lru_cache(maxsize=1)
def _anny_model():
    import anny  # heavy: torch + warp; loaded only when a body is posed
    import torch

    from pipeline.body.anny_fast_load import install

    install()

    return anny.Anny().to(dtype=torch.float64)


def bone_labels() -> tuple[str, ...]:
    """Names of anny's bones, in the order of a pose's second axis."""
    return tuple(_anny_model().bone_labels)


def bone_index(name: str) -> int:
    labels = bone_labels()
    if name not in labels:
        close = [b for b in labels if b.split(".")[0] == name.split(".")[0]][:6] or list(labels[:6])
        raise InvalidInput(f"pose: unknown bone {name!r}; expected an anny bone such as {', '.join(close)}", field="pose")
    return labels.index(name)


@dataclass(frozen=True)
class PosedFrames:
    """A body through a motion: ``vertices_m`` [F, V, 3] in the body frame, ``faces`` [T, 3]."""

    vertices_m: np.ndarray
    faces: np.ndarray


def pose_body(rotvecs_rad: np.ndarray, shape: BodyShape | None = None, batch: int = 16) -> PosedFrames:
    """Skin anny's mesh for each frame of ``rotvecs_rad`` [F, J, 3] (J = len(bone_labels())).

    Frame positions are shifted so the rest pose (all zeros) has its feet on y = 0; the root's rotation turns the
    whole body about the pelvis.
    """
    import roma
    import torch

    model = _anny_model()
    rotvecs = np.asarray(rotvecs_rad, dtype=np.float64)
    if rotvecs.ndim != 3 or rotvecs.shape[1:] != (model.bone_count, 3):
        raise InvalidInput(f"pose: expected rotations of shape [F, {model.bone_count}, 3], got {rotvecs.shape}", field="pose")
    phenotype = {k: torch.tensor([v], dtype=torch.float64) for k, v in (shape or BodyShape()).to_dict().items()}
    labels = list(model.bone_labels)
    frames = []
    with torch.no_grad():
        rest = model(phenotype_kwargs=phenotype)
        heads = {b: rest["bone_poses"][0, i, :3, 3].numpy() for i, b in enumerate(labels)}
        dressing = torch.eye(3, dtype=torch.float64).repeat(model.bone_count, 1, 1)
        for bone, rotation in _dressing_pose(heads).items():
            dressing[labels.index(bone)] = torch.from_numpy(rotation)
        for start in range(0, len(rotvecs), batch):
            chunk = torch.as_tensor(rotvecs[start : start + batch])
            transforms = torch.eye(4, dtype=torch.float64).repeat(len(chunk), model.bone_count, 1, 1)
            # motion turns are about world-aligned axes, so they compose on the left of the dressing pose
            transforms[..., :3, :3] = roma.rotvec_to_rotmat(chunk) @ dressing
            posed = model(pose_parameters=transforms, phenotype_kwargs=phenotype)["vertices"]
            frames.append(posed.numpy())
        dressed = model(pose_parameters={b: _as_homogeneous(dressing[i]) for i, b in enumerate(labels)}, phenotype_kwargs=phenotype)
    vertices = np.concatenate(frames) @ ANNY_TO_OURS.T
    vertices[..., 1] -= float((dressed["vertices"][0].numpy() @ ANNY_TO_OURS.T)[:, 1].min())
    return PosedFrames(vertices_m=vertices, faces=model.get_triangular_faces().numpy().astype(np.int64))


def _as_homogeneous(rotation):
    import torch

    m = torch.eye(4, dtype=torch.float64)
    m[:3, :3] = rotation
    return m[None]


@dataclass(frozen=True)
class SkinnedProxy:
    """A decimated body whose vertices ride on the full mesh: proxy vertex i = sum_k bary[i, k] * full[face[i], k]."""

    faces: np.ndarray
    """[t, 3] proxy triangles."""
    host_faces: np.ndarray
    """[v, 3] full-mesh vertex ids of the triangle each proxy vertex sits on."""
    bary: np.ndarray
    """[v, 3] barycentric weights in that triangle."""

    def apply(self, full_vertices_m: np.ndarray) -> np.ndarray:
        """[..., V, 3] full-mesh positions to [..., v, 3] proxy positions."""
        corners = full_vertices_m[..., self.host_faces, :]
        return np.einsum("...vkc,vk->...vc", corners, self.bary)


def make_proxy(rest_vertices_m: np.ndarray, faces: np.ndarray, n_faces: int) -> SkinnedProxy:
    """Decimate the rest body to about ``n_faces`` triangles and embed the result in the full mesh."""
    import gpytoolbox
    import trimesh

    if n_faces >= len(faces):
        # keep the full mesh: each vertex sits at a corner of a triangle that contains it
        corner_face = np.zeros(len(rest_vertices_m), dtype=np.int64)
        corner_slot = np.zeros(len(rest_vertices_m), dtype=np.int64)
        corner_face[np.asarray(faces).ravel()] = np.repeat(np.arange(len(faces)), 3)
        corner_slot[np.asarray(faces).ravel()] = np.tile(np.arange(3), len(faces))
        host = np.asarray(faces)[corner_face]
        bary = np.eye(3)[corner_slot]
        return SkinnedProxy(faces=np.asarray(faces, dtype=np.int64), host_faces=host, bary=bary)
    coarse_v, coarse_f, _, _ = gpytoolbox.decimate(
        np.asarray(rest_vertices_m, dtype=np.float64), np.asarray(faces, dtype=np.int32), num_faces=n_faces, method="qslim"
    )
    full = trimesh.Trimesh(rest_vertices_m, faces, process=False)
    closest, _, tri_id = trimesh.proximity.closest_point(full, coarse_v)
    host = np.asarray(faces)[tri_id]
    bary = np.clip(trimesh.triangles.points_to_barycentric(full.triangles[tri_id], closest), 0.0, 1.0)
    bary /= bary.sum(axis=1, keepdims=True)
    return SkinnedProxy(faces=np.asarray(coarse_f, dtype=np.int64), host_faces=host, bary=bary)
