"""Build the reference body from anny (MakeHuman CC0 base mesh) in the project's frame and dressing pose.

anny's frame is Z up, facing -Y, in metres, with the character's left (``.L`` bones) on +X. Ours is Y up, facing
+Z: (x, y, z)_ours = (x, z, -y)_anny, a proper rotation, so the character's left stays on +X. anny's rest pose
is an A-pose (upper arms ~48 deg below horizontal) with bent elbows; we straighten the elbows so a sleeve can
follow one straight arm axis, and spread the legs a little so trouser legs do not fuse at the inner thigh.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.body.shape import BodyShape

ANNY_TO_OURS = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""Row-vector map: ours = anny @ ANNY_TO_OURS.T."""

LEG_SPREAD_DEG = 3.0
"""Extra abduction of each thigh (anny's stance leaves ~2 cm between the inner thighs)."""

JOINT_BONES: dict[str, str] = {
    "pelvis": "root",
    "spine_low": "spine04",
    "spine_mid": "spine02",
    "spine_top": "spine01",
    "neck_base": "neck01",
    "neck_top": "neck03",
    "head": "head",
    "clavicle_l": "clavicle.L",
    "clavicle_r": "clavicle.R",
    "shoulder_l": "upperarm01.L",
    "shoulder_r": "upperarm01.R",
    "elbow_l": "lowerarm01.L",
    "elbow_r": "lowerarm01.R",
    "wrist_l": "wrist.L",
    "wrist_r": "wrist.R",
    "hip_l": "upperleg01.L",
    "hip_r": "upperleg01.R",
    "knee_l": "lowerleg01.L",
    "knee_r": "lowerleg01.R",
    "ankle_l": "foot.L",
    "ankle_r": "foot.R",
}
"""Our joint names -> anny bone whose head is that joint (``_l`` = the body's left = +X)."""


@dataclass(frozen=True)
class RawBody:
    """The posed anny mesh in our frame: vertices [V, 3] m, faces [F, 3], joints name -> [3] m."""

    vertices: np.ndarray
    faces: np.ndarray
    joints: dict[str, np.ndarray]
    anny_version: str


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation [3, 3] taking direction ``a`` onto direction ``b`` (Rodrigues)."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis)
    cos = float(np.dot(a, b))
    if sin < 1e-12:
        return np.eye(3)
    k = axis / sin
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + sin * kx + (1 - cos) * kx @ kx


def _axis_rotation(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle_rad) * kx + (1 - np.cos(angle_rad)) * kx @ kx


def _homogeneous(rotation: np.ndarray):
    import torch

    m = torch.eye(4, dtype=torch.float64)
    m[:3, :3] = torch.from_numpy(rotation)
    return m[None]


def _dressing_pose(heads: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-bone rotations (world axes, anny frame) that straighten the elbows and spread the legs."""
    pose: dict[str, np.ndarray] = {}
    for side, sign in (("L", 1.0), ("R", -1.0)):
        upper = heads[f"lowerarm01.{side}"] - heads[f"upperarm01.{side}"]
        fore = heads[f"wrist.{side}"] - heads[f"lowerarm01.{side}"]
        pose[f"lowerarm01.{side}"] = _rotation_between(fore, upper)
        # anny's forward is -Y; abducting the left thigh (+X) is a rotation about -Y by +angle.
        pose[f"upperleg01.{side}"] = _axis_rotation(np.array([0.0, -sign, 0.0]), np.radians(LEG_SPREAD_DEG))
    return pose


def build_raw_body(shape: BodyShape) -> RawBody:
    """Run anny (about a minute the first time on a machine: it builds and caches its model data) and pose it."""
    import anny
    import torch

    from pipeline.body.anny_fast_load import install

    install()

    model = anny.Anny()
    model = model.to(dtype=torch.float64)
    phenotype = {k: torch.tensor([v], dtype=torch.float64) for k, v in shape.to_dict().items()}
    with torch.no_grad():
        rest = model(phenotype_kwargs=phenotype)
        labels = list(model.bone_labels)
        heads = {b: rest["bone_poses"][0, i, :3, 3].numpy().copy() for i, b in enumerate(labels)}
        pose = {b: _homogeneous(r) for b, r in _dressing_pose(heads).items()}
        posed = model(pose_parameters=pose, phenotype_kwargs=phenotype)
    vertices_anny = posed["vertices"][0].numpy()
    joints_anny = {b: posed["bone_poses"][0, i, :3, 3].numpy() for i, b in enumerate(labels)}

    vertices = vertices_anny @ ANNY_TO_OURS.T
    floor_y = float(vertices[:, 1].min())
    vertices[:, 1] -= floor_y
    joints = {}
    for name, bone in JOINT_BONES.items():
        p = joints_anny[bone] @ ANNY_TO_OURS.T
        p[1] -= floor_y
        joints[name] = p.astype(np.float64)
    faces = model.get_triangular_faces().numpy().astype(np.int64)
    return RawBody(
        vertices=np.ascontiguousarray(vertices, dtype=np.float64),
        faces=np.ascontiguousarray(faces),
        joints=joints,
        anny_version=str(anny.__version__),
    )
