"""Seam visibility of a baked texture: colour jumps across UV seams against jumps across edges inside charts.

For every mesh edge shared by two triangles, points along it are looked up in the texture from each side, each a
quarter texel into its own triangle (in UV, perpendicular to the edge). Inside a chart both lookups read
neighbouring texels of one picture; across a seam they read two charts that may sit far apart in the atlas.
A bake without visible seams gives the two kinds of edge about the same mean jump.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pipeline.texture.bake import sample_texture
from pipeline.texture.uv import UVMesh


EIGHT_BIT_STEP = 1.0 / 255.0


@dataclass(frozen=True)
class SeamReport:
    seam_jump: float
    """Mean absolute RGB difference (0..1) across seam edges."""
    interior_jump: float
    """The same across edges inside charts."""
    seam_edges: int
    interior_edges: int

    @property
    def ratio(self) -> float:
        """Seam jump over interior jump, the interior floored at one 8-bit step: below it the PNG holds no
        difference, so a ratio of two smaller numbers would only measure quantisation noise."""
        return self.seam_jump / max(self.interior_jump, EIGHT_BIT_STEP)


def edge_sides(mesh: UVMesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Welded edges used by two faces: ``faces [E, 2]``, the corner slots of the edge in each ``[E, 2, 2]``,
    and whether the two sides share their UVs (False: a seam)."""
    welded = mesh.source_vertex[mesh.faces]  # [F, 3]
    slots = np.array([[0, 1], [1, 2], [2, 0]])
    keys = np.sort(welded[:, slots], axis=-1).reshape(-1, 2)  # [F * 3, 2]
    face = np.repeat(np.arange(len(mesh.faces)), 3)
    slot = np.tile(np.arange(3), len(mesh.faces))
    order = np.lexsort((keys[:, 1], keys[:, 0]))
    keys, face, slot = keys[order], face[order], slot[order]
    pair = np.nonzero((keys[1:] == keys[:-1]).all(1))[0]
    faces = np.stack([face[pair], face[pair + 1]], 1)
    corner_slots = np.stack([slots[slot[pair]], slots[slot[pair + 1]]], 1)  # [E, 2, 2]
    split_a = mesh.faces[faces[:, 0][:, None], corner_slots[:, 0]]  # [E, 2] split vertices of side a
    split_b = mesh.faces[faces[:, 1][:, None], corner_slots[:, 1]]
    same = np.sort(split_a, 1) == np.sort(split_b, 1)
    return faces, corner_slots, same.all(1)


def _lookup_points(mesh: UVMesh, face: np.ndarray, corner_slots: np.ndarray, welded_order: np.ndarray,
                   t: np.ndarray, step_uv: float) -> np.ndarray:
    """UVs ``[E, K, 2]`` of the points at ``t [K]`` along each edge, stepped ``step_uv`` into ``face``."""
    corners = mesh.faces[face[:, None], corner_slots]  # [E, 2]
    # Both sides must walk the edge in the same welded direction.
    flip = mesh.source_vertex[corners[:, 0]] != welded_order
    corners = np.where(flip[:, None], corners[:, ::-1], corners)
    uv0, uv1 = mesh.uvs[corners[:, 0]], mesh.uvs[corners[:, 1]]
    third = mesh.faces[face].sum(1) - corners.sum(1)
    uv2 = mesh.uvs[third]
    along = uv1 - uv0
    normal = np.stack([-along[:, 1], along[:, 0]], 1)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    inward = np.sign(((uv2 - uv0) * normal).sum(1, keepdims=True))
    points = uv0[:, None] + t[None, :, None] * along[:, None]
    return points + (inward * normal)[:, None] * step_uv


def seam_report(mesh: UVMesh, texture: np.ndarray, samples_per_edge: int = 4, max_edges: int = 20000,
                step_texels: float = 0.25, seed: int = 0) -> SeamReport:
    """Mean colour jump across seams and inside charts of ``texture [S, S, 3]`` (floats in [0, 1]).

    ``step_texels`` inside each triangle: closer to the edge than half a texel, a bilinear lookup blends in
    texels whose centres lie outside the chart, which is where an unfilled gutter shows as a seam.
    """
    faces, corner_slots, same = edge_sides(mesh)
    rng = np.random.default_rng(seed)
    size = texture.shape[0]
    t = (np.arange(samples_per_edge) + 0.5) / samples_per_edge
    image = torch.as_tensor(texture, dtype=torch.float32)
    jumps = {}
    for name, chosen in (("seam", ~same), ("interior", same)):
        index = np.nonzero(chosen)[0]
        if len(index) > max_edges:
            index = rng.choice(index, max_edges, replace=False)
        if len(index) == 0:
            jumps[name] = (0.0, 0)
            continue
        first = mesh.faces[faces[index, 0][:, None], corner_slots[index, 0]]
        welded_order = mesh.source_vertex[first[:, 0]]
        sides = [
            _lookup_points(mesh, faces[index, s], corner_slots[index, s], welded_order, t, step_texels / size)
            for s in (0, 1)
        ]
        colours = [sample_texture(image, torch.as_tensor(p.reshape(-1, 2), dtype=torch.float32)) for p in sides]
        jumps[name] = (float((colours[0] - colours[1]).abs().mean()), len(index))
    return SeamReport(jumps["seam"][0], jumps["interior"][0], jumps["seam"][1], jumps["interior"][1])
