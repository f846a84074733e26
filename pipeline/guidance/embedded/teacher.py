"""The embedded guide's teacher: a surface the template lacks, which the target views are renders of.

The template is refined (midpoint subdivision), each new vertex is lifted off the template's flat facets onto the
smooth surface they sample (Phong tessellation with crease-aware normals, pipeline.geometry.phong: a garment is not
faceted at the template's edges; a teacher that kept the facets scored every stage by how well it kept the
template's own triangles, and the template's normals always won), and each vertex is displaced along the
template's normal by the dressed surface's relief (``surface_height``: folds, pleats, hems'
turned-back thickness, seam ridges, pocket and placket edges, buttons, collar volume ...). The masks, depths and
occlusions of the target views are then the teacher's, not the template's: a stage that fits the views can gain
geometry the template does not have, and a stage can be scored against the teacher (``truth``), which no optimiser
ever sees.

Shading still happens at each rendered pixel's *rest* point (its pre-image on the template, interpolated) with the
template normal bent by the relief's gradient: that bent normal is, to first order, the normal of the continuous
displaced surface, so the views' normals and colours agree with the teacher's geometry, including relief finer
than the teacher's triangles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from trimesh.remesh import subdivide

from pipeline.geometry.normals import vertex_normals
from pipeline.geometry.phong import lifted_onto_smooth_surface
from pipeline.guidance.base import GuidanceTruth
from pipeline.guidance.embedded.chart import Probe
from pipeline.guidance.embedded.surface import SurfaceLook, albedo_linear, surface_height
from pipeline.parse.colors import linear_to_srgb

TARGET_EDGE_M = 0.006
"""Refine until the mean edge is at most this (about a draft guidance pixel): the relief's folds, pleats, hems and
pockets then show in the silhouette."""
MAX_FACES = 120_000
"""...but never past this many triangles (keeps the teacher's raster cost within ~10% of a draft splats stage)."""


@dataclass(frozen=True)
class TeacherSurface:
    """The refined, displaced template (metres, Y up), with each vertex's rest point on the template."""

    vertices_m: np.ndarray
    """``[T, 3]`` displaced vertex positions."""
    faces: np.ndarray
    """``[G, 3]`` triangles."""
    rest_m: np.ndarray
    """``[T, 3]`` the point of the template's smooth surface each vertex was displaced from."""
    rest_normals: np.ndarray
    """``[T, 3]`` unit template normals at the rest points."""
    height_m: np.ndarray
    """``[T]`` the displacement along ``rest_normals``."""


def mean_edge_m(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Mean triangle edge length of a mesh (metres)."""
    tri = vertices[faces]
    return float(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).mean())


def refined(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, target_edge_m: float = TARGET_EDGE_M,
            max_faces: int = MAX_FACES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh subdivided (at least once: 4x faces) until its mean edge is ``target_edge_m`` or another level
    would pass ``max_faces``; with its normals interpolated (unit length). New vertices lie on the template."""
    v, f, n = np.asarray(vertices, np.float64), np.asarray(faces, np.int64), np.asarray(normals, np.float64)
    while True:
        v, f, attrs = subdivide(v, f, vertex_attributes={"normal": n})
        n = attrs["normal"]
        n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        if mean_edge_m(v, f) <= target_edge_m or len(f) * 4 > max_faces:
            return v, f, n


def build_teacher(look: SurfaceLook, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray | None = None,
                  target_edge_m: float = TARGET_EDGE_M, max_faces: int = MAX_FACES) -> TeacherSurface:
    """The teacher surface of the dressed template ``look`` describes (see the module doc)."""
    normals = vertex_normals(vertices, faces) if normals is None else normals
    on_facets, tris, rest_normals = refined(vertices, faces, normals, target_edge_m, max_faces)
    rest = lifted_onto_smooth_surface(on_facets, vertices, faces)
    # Relief finer than the teacher's edges cannot be geometry: the weave is averaged over one edge.
    footprint = np.full(len(rest), mean_edge_m(rest, tris))
    height = surface_height(look, Probe(look.frame, rest), footprint)
    return TeacherSurface(rest + height[:, None] * rest_normals, tris, rest, rest_normals, height)


class TeacherTruth(GuidanceTruth):
    """The teacher as a scoring truth: its mesh, and its albedo at points on (or within millimetres of) it."""

    def __init__(self, teacher: TeacherSurface, look: SurfaceLook) -> None:
        super().__init__(vertices_m=teacher.vertices_m, faces=teacher.faces)
        self._teacher = teacher
        self._look = look
        self._tree = cKDTree(teacher.vertices_m)
        self._footprint_m = mean_edge_m(teacher.rest_m, teacher.faces) * 0.5

    def rest_points(self, points_m: np.ndarray) -> np.ndarray:
        """``[N, 3]`` pre-images on the template of points near the teacher: the nearest teacher vertex's rest
        point, moved by the query's offset from that vertex within the tangent plane."""
        points = np.asarray(points_m, np.float64)
        _, idx = self._tree.query(points)
        offset = points - self._teacher.vertices_m[idx]
        n = self._teacher.rest_normals[idx]
        return self._teacher.rest_m[idx] + offset - (offset * n).sum(1, keepdims=True) * n

    def albedo_srgb(self, points_m: np.ndarray, footprint_m: float | None = None) -> np.ndarray:
        """``[N, 3]`` the teacher's true albedo (sRGB, [0, 1], no lighting) at points near its surface."""
        rest = self.rest_points(points_m)
        footprint = np.full(len(rest), self._footprint_m if footprint_m is None else float(footprint_m))
        return np.clip(linear_to_srgb(albedo_linear(self._look, rest, footprint)), 0.0, 1.0)
