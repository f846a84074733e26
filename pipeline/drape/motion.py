"""Built-in body motions and user poses, as per-frame bone rotations for ``pipeline.body.pose.pose_body``.

Angles are anny ``local-ref`` rotation vectors: X points to the body's left, Y to its back, Z up (anny's world
axes). A negative X turn swings a leg or arm forward; a negative Y turn lifts the left arm sideways, a positive Y
turn the right arm. Every motion starts exactly at the rest pose and eases in, so the garment draped at rest is a
valid first frame.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from pipeline.errors import InvalidInput

MOTIONS: tuple[str, ...] = ("rest", "arms_raised", "walk", "turn", "pose")
DEFAULT_SECONDS = {"rest": 1.0, "arms_raised": 2.0, "walk": 2.0, "turn": 2.0, "pose": 1.5}

ARMS_RAISED_DEG = 60.0
WALK_PERIOD_S = 1.0
WALK_HIP_DEG = 22.0
WALK_KNEE_DEG = 30.0
WALK_ARM_DEG = 12.0
TURN_DEG = 90.0
EASE_IN_S = 0.5
POSE_REACH_S = 1.0


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def frame_times(fps: float, seconds: float) -> np.ndarray:
    """[F] times in seconds, frame 0 at t = 0 and the last at ``seconds``."""
    if fps <= 0 or seconds <= 0:
        raise InvalidInput(f"motion: fps and seconds must be positive, got {fps} and {seconds}", field="motion")
    return np.arange(int(round(seconds * fps)) + 1) / fps


def parse_pose(pose: Mapping[str, object], labels: tuple[str, ...]) -> dict[int, np.ndarray]:
    """``{bone: [rx, ry, rz] degrees}`` to ``{bone index: rotation vector in radians}``, refusing unknown bones."""
    if not isinstance(pose, Mapping) or not pose:
        raise InvalidInput("pose: expected an object of bone name -> [rx, ry, rz] degrees", field="pose")
    parsed: dict[int, np.ndarray] = {}
    for bone, value in pose.items():
        if bone not in labels:
            raise InvalidInput(f"pose: unknown bone {bone!r}; bones are anny's, e.g. upperarm01.L, lowerleg01.R", field="pose")
        vec = np.asarray(value, dtype=np.float64) if isinstance(value, (list, tuple)) else np.zeros(0)
        if vec.shape != (3,) or not np.all(np.isfinite(vec)) or np.abs(vec).max() > 180.0:
            raise InvalidInput(f"pose.{bone}: expected [rx, ry, rz] in degrees within ±180, got {value!r}", field="pose")
        parsed[labels.index(bone)] = np.radians(vec)
    return parsed


def motion_rotations(
    name: str,
    labels: tuple[str, ...],
    fps: float,
    seconds: float | None = None,
    pose: Mapping[str, object] | None = None,
) -> np.ndarray:
    """Per-frame rotation vectors [F, J, 3] (radians) of motion ``name`` over ``labels`` (anny's bone order)."""
    if name not in MOTIONS:
        raise InvalidInput(f"motion: unknown motion {name!r}; expected one of {', '.join(MOTIONS)}", field="motion")
    if name == "pose" and pose is None:
        raise InvalidInput("pose: motion 'pose' needs a pose (bone name -> [rx, ry, rz] degrees)", field="pose")
    t = frame_times(fps, seconds if seconds is not None else DEFAULT_SECONDS[name])
    rot = np.zeros((len(t), len(labels), 3))
    bone = {label: i for i, label in enumerate(labels)}
    ease = _smoothstep(t / EASE_IN_S)
    if name == "arms_raised":
        lift = np.radians(ARMS_RAISED_DEG) * _smoothstep(t / max(t[-1] * 0.75, 1e-9))
        rot[:, bone["upperarm01.L"], 1] = -lift
        rot[:, bone["upperarm01.R"], 1] = lift
    elif name == "walk":
        phase = 2.0 * np.pi * t / WALK_PERIOD_S
        swing = np.sin(phase) * ease
        rot[:, bone["upperleg01.L"], 0] = -np.radians(WALK_HIP_DEG) * swing
        rot[:, bone["upperleg01.R"], 0] = np.radians(WALK_HIP_DEG) * swing
        # the knee bends while its leg swings forward
        rot[:, bone["lowerleg01.L"], 0] = np.radians(WALK_KNEE_DEG) * np.maximum(0.0, np.sin(phase + np.pi / 3)) * ease
        rot[:, bone["lowerleg01.R"], 0] = np.radians(WALK_KNEE_DEG) * np.maximum(0.0, -np.sin(phase + np.pi / 3)) * ease
        rot[:, bone["upperarm01.L"], 0] = np.radians(WALK_ARM_DEG) * swing
        rot[:, bone["upperarm01.R"], 0] = -np.radians(WALK_ARM_DEG) * swing
    elif name == "turn":
        rot[:, bone["root"], 2] = np.radians(TURN_DEG) * _smoothstep(t / max(t[-1], 1e-9))
    elif name == "pose":
        reach = _smoothstep(t / POSE_REACH_S)
        for index, rotvec in parse_pose(pose, labels).items():
            rot[:, index] = reach[:, None] * rotvec
    return rot
