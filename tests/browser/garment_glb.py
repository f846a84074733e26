"""A small textured garment GLB for the viewer tests: an open tube (waist and hem openings) around a box body."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygltflib
import trimesh
from PIL import Image

TUBE_RADIUS_M = 0.2
TUBE_BOTTOM_M = 0.6
TUBE_TOP_M = 1.0
# Texture stripes: the viewer test tells rotation and texture on/off apart by these colours.
BLUE_RGB = (30, 60, 200)
YELLOW_RGB = (220, 200, 40)


NORMAL_BANDS = 8
"""Rows of the optional normal map: tangent-space normals tilted alternately +u / -u, band by band up the tube."""


def _banded_normal_map(size: int = 64) -> Image.Image:
    tilt = np.where((np.arange(size) * NORMAL_BANDS // size) % 2 == 0, 0.7, -0.7)
    normals = np.zeros((size, size, 3))
    normals[..., 0] = tilt[:, None]
    normals[..., 2] = np.sqrt(1.0 - tilt[:, None] ** 2)
    return Image.fromarray(np.round((normals * 0.5 + 0.5) * 255).astype(np.uint8))


def _tube(around: int = 32, rows: int = 9, normal_map: bool = False) -> trimesh.Trimesh:
    """Open tube with a UV seam (the seam column duplicated, as exporters write it), optionally normal-mapped."""
    angles = np.linspace(0.0, 2.0 * np.pi, around + 1)
    heights = np.linspace(TUBE_BOTTOM_M, TUBE_TOP_M, rows)
    a, h = np.meshgrid(angles, heights)
    vertices = np.stack([TUBE_RADIUS_M * np.cos(a), h, TUBE_RADIUS_M * np.sin(a)], axis=-1).reshape(-1, 3)
    uv = np.stack([a / (2.0 * np.pi), (h - TUBE_BOTTOM_M) / (TUBE_TOP_M - TUBE_BOTTOM_M)], axis=-1).reshape(-1, 2)
    v = np.arange(rows * (around + 1)).reshape(rows, around + 1)
    quads = np.stack([v[:-1, :-1], v[1:, :-1], v[:-1, 1:], v[:-1, 1:], v[1:, :-1], v[1:, 1:]], axis=-1)
    faces = quads.reshape(-1, 3)
    # Quarter-turn stripes: seen from +Z, the tube's left front is one colour and its right front the other, and a
    # quarter turn swaps them.
    texture = np.zeros((64, 64, 3), np.uint8)
    for quarter in range(4):
        texture[:, quarter * 16 : (quarter + 1) * 16] = YELLOW_RGB if quarter % 2 else BLUE_RGB
    material = trimesh.visual.material.PBRMaterial(
        baseColorTexture=Image.fromarray(texture), baseColorFactor=[255, 255, 255, 255], metallicFactor=0.0,
        normalTexture=_banded_normal_map() if normal_map else None,
    )
    visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
    return trimesh.Trimesh(vertices=vertices, faces=faces, visual=visual, process=False)


def write_garment_glb(path: Path, with_body: bool = True, normal_map: bool = False) -> Path:
    """Write the test garment to ``path``; its node extras label the openings as the exporter does."""
    scene = trimesh.Scene()
    scene.add_geometry(_tube(normal_map=normal_map), node_name="garment", geom_name="garment")
    if with_body:
        body = trimesh.creation.box(extents=(0.25, 1.6, 0.15))
        body.apply_translation((0.0, 0.8, 0.0))
        scene.add_geometry(body, node_name="body", geom_name="body")
    gltf = pygltflib.GLTF2.load_from_bytes(scene.export(file_type="glb"))
    for node in gltf.nodes:
        if node.name == "garment":
            node.extras = {
                "openings": {
                    "waist": {"center": [0.0, TUBE_TOP_M, 0.0]},
                    "hem": {"center": [0.0, TUBE_BOTTOM_M, 0.0]},
                }
            }
    path.write_bytes(b"".join(gltf.save_to_bytes()))
    return path


def write_motion_glb(path: Path, frames: int = 5, step_m: float = 0.05) -> Path:
    """animation.glb as the drape stage writes it (its own writer): the tube sliding along +X by ``step_m`` a frame
    over one second, beside a still box body."""
    from pipeline.drape.gltf import MeshPart, write_animation

    tube = _tube()
    body = trimesh.creation.box(extents=(0.25, 1.6, 0.15))
    body.apply_translation((0.0, 0.8, 0.0))
    shifts = np.arange(frames)[:, None, None] * np.array([step_m, 0.0, 0.0])
    garment_frames = np.asarray(tube.vertices)[None] + shifts
    body_frames = np.repeat(np.asarray(body.vertices)[None], frames, axis=0)
    parts = [
        MeshPart("garment", garment_frames, np.asarray(tube.faces), (0.8, 0.1, 0.1, 1.0), double_sided=True),
        MeshPart("body", body_frames, np.asarray(body.faces), (0.6, 0.5, 0.4, 1.0)),
    ]
    write_animation(path, parts, np.linspace(0.0, 1.0, frames))
    return path
