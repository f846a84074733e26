"""Reading the template and writing the deformer's meshes, opening labels and normal previews."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
import trimesh
from PIL import Image

from pipeline.deform.metrics import loop_perimeter
from pipeline.deform.render_ops import render_geometry
from pipeline.errors import InvalidInput
from pipeline.export.mesh_source import read_openings
from pipeline.render.cameras import orbit_cameras


def read_garment(mesh_path: Path, openings_path: Path) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """``verts [V, 3]`` metres, ``faces [F, 3]`` and label -> loop of a garment PLY and its openings JSON."""
    mesh = trimesh.load(mesh_path, process=False, force="mesh")  # keep vertex order: the loops index it
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(faces) == 0:
        raise InvalidInput(f"{mesh_path.name}: expected a triangle mesh, found no faces", field=mesh_path.name)
    return verts, faces, read_openings(openings_path, len(verts))


def read_openings_header(openings_path: Path) -> dict[str, object]:
    """The openings file's keys other than the loops (category, convention), to carry into later files."""
    data = json.loads(openings_path.read_text(encoding="utf-8"))
    return {k: v for k, v in data.items() if k != "openings"} if isinstance(data, dict) else {}


def write_garment(
    verts_m: np.ndarray,
    faces: np.ndarray,
    openings: dict[str, np.ndarray],
    mesh_path: Path,
    openings_path: Path,
    header: dict[str, object] | None = None,
) -> None:
    """Write a binary PLY and its openings JSON (``header`` keys + ``openings: [{label, loop, perimeter_m,
    center_m}]``, the template's layout)."""
    mesh_path.write_bytes(trimesh.Trimesh(verts_m, faces, process=False).export(file_type="ply", encoding="binary"))
    records = [
        {
            "label": label,
            "loop": [int(i) for i in loop],
            "perimeter_m": round(loop_perimeter(verts_m, loop), 6),
            "center_m": [round(float(c), 6) for c in verts_m[loop].mean(0)],
        }
        for label, loop in openings.items()
    ]
    document = {**(header or {}), "openings": records}
    openings_path.write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")


def write_normal_preview(verts_m: np.ndarray, faces: np.ndarray, path: Path, size_px: int = 256) -> None:
    """A three-quarter front view of the mesh's world normals as RGB ``(n + 1) / 2`` on white, saved as PNG."""
    centre = 0.5 * (verts_m.min(0) + verts_m.max(0))
    radius = float(np.linalg.norm(verts_m - centre, axis=1).max())
    fov_deg = 35.0
    distance = 1.15 * radius / np.sin(np.radians(fov_deg / 2))
    cams = orbit_cameras(15.0, 30.0, distance, fov_deg, size_px, target=tuple(centre))
    v = torch.tensor(verts_m, dtype=torch.float32)
    f = torch.tensor(faces, dtype=torch.int64)
    with torch.no_grad():
        render = render_geometry(v, f, cams, True)
        normals = torch.where(
            ((render.normals * render.view_dirs).sum(-1, keepdim=True) > 0), -render.normals, render.normals
        )
        image = render.to_image(0.5 * (normals + 1.0))
        covered = render.to_image(torch.ones_like(normals[:, :1]))
        image = image + (1.0 - covered)  # white background
    Image.fromarray((image[0].clamp(0, 1).numpy() * 255).astype(np.uint8)).save(path)
