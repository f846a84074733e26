"""Template files: ``template.ply`` (trimesh binary PLY, metres) and ``template.openings.json``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pipeline.template.openings import Opening

PLY_NAME = "template.ply"
OPENINGS_NAME = "template.openings.json"


def write_template_ply(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    import trimesh

    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    path.write_bytes(mesh.export(file_type="ply", encoding="binary"))


def read_template_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices [V, 3] float64 and faces [F, 3] int64 of a template.ply, in file order."""
    import trimesh

    mesh = trimesh.load(path, file_type="ply", process=False)
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def openings_document(category: str, openings: list[Opening] | tuple[Opening, ...]) -> dict:
    """The template.openings.json content. ``arm_l`` / ``leg_l``: the garment's left, +X of a body facing +Z."""
    return {
        "category": category,
        "convention": "arm_l/leg_l are on the garment's left: the +X side of a body facing +Z (Y up, metres)",
        "openings": [o.to_dict() for o in openings],
    }


def write_openings(path: Path, category: str, openings) -> None:
    path.write_text(json.dumps(openings_document(category, openings), indent=2) + "\n")


BODY_NAME = "template.body.json"
"""The body the template was made for: its anny shape and the tape measurements the pattern was cut to."""


def write_made_for(path: Path, body) -> None:
    """``template.body.json`` for ``body`` (a pipeline.body.Body): later stages drape and preview on this body."""
    document = {
        "shape": body.shape.to_dict(),
        "measurements_m": body.measurements.to_dict(),
        "anny_version": body.anny_version,
    }
    path.write_text(json.dumps(document, indent=2) + "\n")


def read_made_for(path: Path):
    """The BodyShape a template was made for, or None when the file is absent (templates of earlier versions were
    all made for the reference body)."""
    from pipeline.body.shape import BodyShape

    if not path.is_file():
        return None
    return BodyShape.from_dict(json.loads(path.read_text())["shape"])
