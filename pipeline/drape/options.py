"""A job's drape options, checked: the one place that says what ``motion``, ``body``, ``pose``, ``tightness``,
``seconds``, ``fps`` and ``fabric`` may be. The drape stage and the command line read them here, and so does the API at submit
(which is why this module needs only numpy: no anny, torch or cloth engine).

Values may also be strings, as ``--option KEY=VALUE`` gives them (``body`` and ``pose`` as JSON).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pipeline.body.bones import ANNY_BONES
from pipeline.body.shape import BodyShape
from pipeline.cloth.fabrics import FABRICS
from pipeline.drape.motion import MOTIONS, parse_pose
from pipeline.errors import InvalidInput

TIGHTNESS_RANGE = (0.8, 1.2)
"""Scale of the garment's rest shape."""
SECONDS_RANGE = (0.05, 10.0)
"""Length of the motion."""
FPS_RANGE = (1.0, 60.0)
"""Frames per second of the animation."""
MAX_BONE_NAME_CHARS = 40
"""Longer than any anny bone name; a longer key is refused before it is echoed in an error message."""


@dataclass(frozen=True)
class DrapeOptions:
    """What the drape stage will do, every value checked (None: the stage's default)."""

    motion: str
    seconds: float | None
    shape: BodyShape | None
    pose: Mapping[str, Any] | None
    tightness: float | None
    fps: float | None
    fabric: str | None


def _json_option(options: Mapping[str, Any], key: str) -> Mapping[str, Any] | None:
    value = options.get(key)
    if value is None or isinstance(value, Mapping):
        return value
    try:
        parsed = json.loads(value) if isinstance(value, str) else None
    except json.JSONDecodeError:
        parsed = None
    if not isinstance(parsed, Mapping):
        raise InvalidInput(f"{key}: expected a JSON object, got {value!r}", field=key)
    return parsed


def _float_option(options: Mapping[str, Any], key: str, bounds: tuple[float, float]) -> float | None:
    value = options.get(key)
    if value is None:
        return None
    low, high = bounds
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if not low <= number <= high:  # NaN fails this too
        raise InvalidInput(f"{key}: expected a number in [{low}, {high}], got {value!r}", field=key)
    return number


def _fabric_option(options: Mapping[str, Any]) -> str | None:
    fabric = options.get("fabric")
    if fabric is not None and fabric not in FABRICS:
        raise InvalidInput(f"fabric: unknown fabric {fabric!r}; expected one of {', '.join(FABRICS)}", field="fabric")
    return fabric


def _checked_pose(pose: Mapping[str, Any], labels: tuple[str, ...]) -> Mapping[str, Any]:
    """The pose, its size bounded (each bone at most once, names short) before ``parse_pose`` reads its values."""
    if len(pose) > len(labels):
        raise InvalidInput(f"pose: expected at most {len(labels)} bones (anny has that many), got {len(pose)}",
                           field="pose")
    for bone in pose:
        if not isinstance(bone, str) or len(bone) > MAX_BONE_NAME_CHARS:
            raise InvalidInput(f"pose: bone names are at most {MAX_BONE_NAME_CHARS} characters, e.g. upperarm01.L",
                               field="pose")
    parse_pose(pose, labels)
    return pose


def parse_drape_options(options: Mapping[str, Any], labels: tuple[str, ...] = ANNY_BONES) -> DrapeOptions:
    """The drape options a job's options describe; a bad value raises InvalidInput naming its field.

    ``labels`` are the body's bone names (anny's by default), which a pose may turn.
    """
    motion = str(options.get("motion", "walk"))
    if motion not in MOTIONS:
        raise InvalidInput(f"motion: unknown motion {motion!r}; expected one of {', '.join(MOTIONS)}", field="motion")
    body = _json_option(options, "body")
    pose = _json_option(options, "pose")
    if pose is not None and motion == "walk" and "motion" not in options:
        motion = "pose"
    if motion == "pose" and pose is None:
        raise InvalidInput("pose: motion 'pose' needs a pose (bone name -> [rx, ry, rz] degrees)", field="pose")
    seconds = _float_option(options, "seconds", SECONDS_RANGE)
    fps = _float_option(options, "fps", FPS_RANGE)
    return DrapeOptions(
        motion=motion,
        seconds=seconds,
        shape=BodyShape.from_dict(dict(body)) if body is not None else None,
        pose=_checked_pose(pose, labels) if pose is not None else None,
        tightness=_float_option(options, "tightness", TIGHTNESS_RANGE),
        fps=fps,
        fabric=_fabric_option(options),
    )
