"""The optional ``drape`` stage and the ``garmentdreamer drape`` command's core: options in, GLBs + metrics out.

Job options (all but ``drape`` optional): ``{"drape": true, "motion": "walk", "body": {"height": 0.7, ...},
"tightness": 1.0, "seconds": 2.0, "fps": 24, "fabric": "denim", "pose": {"upperarm01.L": [0, -40, 0]}}``, checked
by ``pipeline.drape.options`` (which the API uses at submit too). The fabric defaults to the material ``spec.json``
names.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.cloth.fabrics import FABRICS
from pipeline.geometry.weld import weld
from pipeline.drape.drape import DrapeConfig, DrapeRequest, DrapeResult, drape_garment
from pipeline.drape.gltf import MeshPart, write_animation, write_still
from pipeline.drape.interfacing import face_bend_scale, face_stretch_scale
from pipeline.drape.options import parse_drape_options
from pipeline.errors import InvalidInput
from pipeline.stage import StageContext, StageResult

DRAPED_FILE = "draped.glb"
ANIMATION_FILE = "animation.glb"
GARMENT_RGBA = (0.55, 0.16, 0.18, 1.0)
BODY_RGBA = (0.80, 0.70, 0.62, 1.0)


def request_from_options(options: Mapping[str, Any]) -> tuple[DrapeRequest, DrapeConfig]:
    """The drape request and config a job's options describe; bad values name their field."""
    checked = parse_drape_options(options)
    request = DrapeRequest(motion=checked.motion, seconds=checked.seconds, shape=checked.shape, pose=checked.pose)
    config = DrapeConfig()
    if checked.tightness is not None:
        config = dataclasses.replace(config, tightness=checked.tightness)
    if checked.fps is not None:
        config = dataclasses.replace(config, fps=checked.fps)
    if checked.fabric is not None:
        config = dataclasses.replace(config, material=checked.fabric)
    return request, config


def spec_material(workdir: Path) -> str | None:
    """The material the prompt named (``spec.json``), if the parse stage ran in this folder and it is one we model."""
    spec = workdir / "spec.json"
    if not spec.is_file():
        return None
    material = json.loads(spec.read_text()).get("material")
    return material if material in FABRICS else None


def write_outputs(result: DrapeResult, out_dir: Path) -> tuple[str, ...]:
    """draped.glb (garment at rest + body, two nodes) and animation.glb (both playing the motion)."""
    garment = MeshPart("garment", result.garment_frames_m, result.garment_faces, GARMENT_RGBA, double_sided=True)
    body = MeshPart("body", result.body_frames_m, result.body_faces, BODY_RGBA)
    write_still(out_dir / DRAPED_FILE, [garment, body])
    write_animation(out_dir / ANIMATION_FILE, [garment, body], result.times_s)
    return DRAPED_FILE, ANIMATION_FILE


def drape_metrics(result: DrapeResult) -> dict[str, Any]:
    """What lands under ``drape`` in metrics.json: the summary plus one record per frame."""
    return {**result.summary, "per_frame": result.frame_metrics}


def load_garment_file(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A garment mesh from .ply / .obj / .glb / .gltf / .stl (all nodes merged), welded, in metres."""
    import trimesh

    if not path.is_file():
        raise InvalidInput(f"garment: no such file {str(path)!r}", field="garment")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise InvalidInput(f"garment: could not read {path.name} as a mesh ({exc})", field="garment") from None
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if faces.ndim != 2 or len(faces) == 0:
        raise InvalidInput(f"garment: {path.name} holds no triangles", field="garment")
    return weld(np.asarray(mesh.vertices, dtype=np.float64), faces)


@dataclasses.dataclass(frozen=True)
class JobDrape:
    """What a job folder's drape is made of: its most refined garment mesh (welded), the request and config its
    options and files describe, and each face's stretch multiple (interfacing) and bending multiple (the lapels' and
    collar's pressed creases)."""

    source: str
    vertices_m: np.ndarray
    faces: np.ndarray
    request: DrapeRequest
    config: DrapeConfig
    face_stretch_scale: np.ndarray | None
    face_bend_scale: np.ndarray | None


def job_drape(workdir: Path, options: Mapping[str, Any]) -> JobDrape:
    """The drape of the job in ``workdir`` with ``options``, as the stage runs it (``bench.drape_sewn --job`` too)."""
    from pipeline.export.mesh_source import load_garment
    from pipeline.template.io import BODY_NAME, read_made_for

    request, config = request_from_options(options)
    if config.material is None:
        config = dataclasses.replace(config, material=spec_material(workdir))
    made_for = read_made_for(workdir / BODY_NAME)
    if made_for is not None:
        request = dataclasses.replace(request, made_for=made_for)
    garment = load_garment(workdir)
    vertices, faces = weld(garment.vertices, garment.faces)  # a textured mesh is split along its UV seams
    return JobDrape(garment.source, vertices, faces, request, config, face_stretch_scale(workdir, vertices, faces),
                    face_bend_scale(workdir, vertices, faces))


def run_drape(ctx: StageContext) -> StageResult:
    """Drape the job's most refined garment mesh on the body and play the requested motion."""
    job = job_drape(ctx.workdir, ctx.params.options)
    result = drape_garment(job.vertices_m, job.faces, job.request, job.config, progress=ctx.progress,
                           face_stretch_scale=job.face_stretch_scale, face_bend_scale=job.face_bend_scale)
    files = write_outputs(result, ctx.workdir)
    ctx.preview(DRAPED_FILE)
    return StageResult(files=files, metrics=drape_metrics(result))
