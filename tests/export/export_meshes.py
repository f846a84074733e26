"""Small open meshes built here, so the export tests do not depend on the template generator.

A uniquely named module (not conftest) so tests can import it under pytest's default import mode."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from pipeline.export.validate import validate_gltf, validator_available


def open_tube(radius_m=0.2, height_m=0.6, rings=12, segments=32, y0_m=0.8):
    """An open cylinder around the Y axis: ``[V, 3]`` vertices, ``[F, 3]`` faces (outward), and its two rims."""
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    heights = np.linspace(y0_m, y0_m + height_m, rings)
    vertices = np.array([[radius_m * np.sin(a), y, radius_m * np.cos(a)] for y in heights for a in angles])
    faces = []
    for r in range(rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            faces += [[a, b, b + segments], [a, b + segments, a + segments]]
    faces = np.array(faces, dtype=np.int64)
    rims = {"hem": np.arange(segments), "waist": np.arange(segments) + (rings - 1) * segments}
    return vertices, faces, rims


def write_template(folder: Path, vertices, faces, openings, stem="template") -> None:
    """Write ``<stem>.ply`` and ``<stem>.openings.json`` as a mesh stage would."""
    trimesh.Trimesh(vertices, faces, process=False).export(folder / f"{stem}.ply")
    (folder / f"{stem}.openings.json").write_text(
        json.dumps({"openings": {k: [int(i) for i in v] for k, v in openings.items()}})
    )


def assert_glb_valid(folder: Path, data: bytes, name: str = "t.glb") -> None:
    """The Khronos glTF-Validator finds no error and no warning in ``data`` (skipped where it is not installed)."""
    if validator_available():
        (folder / name).write_bytes(data)
        report = validate_gltf(folder / name)
        assert report.errors == 0 and report.warnings == 0, report.messages
