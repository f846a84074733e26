"""Fixtures: a stage folder with an open tube as fine.ply and views of a known colour field as views.npz."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import torch
import trimesh

sys.path.insert(0, str(Path(__file__).parent))

from texture_scenes import field_views, open_tube, ring_cameras  # noqa: E402

from pipeline.deform.guidance import Guidance, write_views  # noqa: E402


def write_stage_inputs(folder: Path, size_px: int = 96, n_views: int = 24) -> None:
    vertices, faces, rims = open_tube()
    trimesh.Trimesh(vertices, faces, process=False).export(folder / "fine.ply")
    (folder / "fine.openings.json").write_text(json.dumps(
        {"category": "skirt", "openings": [{"label": k, "loop": [int(i) for i in v]} for k, v in rims.items()]}))
    cams = ring_cameras(n_views, size_px)
    rgb, mask = field_views(vertices, faces, cams)
    write_views(folder / "views.npz", Guidance(cams, rgb, mask, torch.zeros_like(rgb)))

