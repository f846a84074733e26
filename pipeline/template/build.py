"""build_template: spec + seed + body -> a smooth, open, simulation-ready garment mesh with labelled openings."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.body import Body
from pipeline.parse.spec import GarmentSpec
from pipeline.presets import TemplateConfig
from pipeline.template.field import garment_field
from pipeline.template.fitting import push_outside
from pipeline.template.openings import Opening, TemplateError, cut_openings, label_loops
from pipeline.template.params import TemplateParams, derive_params
from pipeline.template.quality_fix import repair_small_angles
from pipeline.template.remesh import remesh_open_surface
from pipeline.geometry.quality import face_areas_m2, min_angle_deg
from pipeline.geometry.topology import boundary_loops

BUDGET_FILL = 0.85
"""Aim at this fraction of the vertex budget (the remesher lands within a few percent of its target)."""
REMESH_ATTEMPTS = 4


@dataclass(frozen=True)
class GarmentTemplate:
    vertices: np.ndarray
    """[V, 3] float64, metres."""
    faces: np.ndarray
    """[F, 3] int64, normals pointing away from the body."""
    openings: tuple[Opening, ...]
    params: TemplateParams


TYPICAL_AREA_M2 = {
    "t-shirt": 0.6,
    "long-sleeve shirt": 0.85,
    "tank top": 0.45,
    "hoodie": 0.9,
    "dress": 1.0,
    "skirt": 0.45,
    "trousers": 1.0,
    "shorts": 0.45,
    "jumpsuit": 1.45,
}
"""Rough garment areas on the average body; they only pick the marching-cubes resolution before the real area
is known (a surface much finer than the target edge costs the remesher time for nothing)."""
MC_SPACING_PER_EDGE = 0.9


def _extract_surface(params: TemplateParams, body: Body, config: TemplateConfig):
    from scipy import ndimage
    from skimage.measure import marching_cubes

    field = garment_field(params, body, config.field_blur_cells)
    edge_guess = edge_length_for_budget(TYPICAL_AREA_M2[params.category], config.vertex_budget)
    spacing = float(np.clip(MC_SPACING_PER_EDGE * edge_guess, 0.5 * field.spacing_m, 2.0 * field.spacing_m))
    values = field.values
    if abs(spacing - field.spacing_m) > 0.05 * field.spacing_m:
        values = ndimage.zoom(values, field.spacing_m / spacing, order=1, mode="nearest", grid_mode=False)
    steps = field.spacing_m * (np.array(field.values.shape) - 1) / (np.array(values.shape) - 1)
    verts, faces, _, _ = marching_cubes(values, 0.0, spacing=tuple(float(s) for s in steps))
    return verts + field.origin_m, faces.astype(np.int64)


def edge_length_for_budget(area_m2: float, vertex_budget: int) -> float:
    """Edge length of an equilateral mesh of ``area_m2`` with BUDGET_FILL x ``vertex_budget`` vertices (F ~ 2V)."""
    vertices = BUDGET_FILL * vertex_budget
    return float(np.sqrt(2.0 * area_m2 / (np.sqrt(3.0) * vertices)))


def orient_outwards(body: Body, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces of an open garment wound so their normals point away from the body."""
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centres = tri.mean(axis=1)
    away = centres - body.distance_query().closest_points(centres)
    return faces if np.sum(np.einsum("ij,ij->i", normals, away)) >= 0 else faces[:, ::-1].copy()


class _Projector:
    """Closest points on the cut surface (keeps repaired vertices on the garment's shape)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        import gpytoolbox

        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        self.faces = np.ascontiguousarray(faces, dtype=np.int64)
        self.tree = gpytoolbox.squared_distance_precompute(self.vertices, self.faces)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        import gpytoolbox

        _, index, bary = gpytoolbox.squared_distance(
            np.ascontiguousarray(points, dtype=np.float64), self.vertices, self.faces, use_cpp=True, cpp_aabb=self.tree
        )
        return np.einsum("nk,nkd->nd", bary, self.vertices[self.faces[index]])


def build_template(
    spec: GarmentSpec, seed: int, config: TemplateConfig, body: Body, progress=lambda f, m: None
) -> GarmentTemplate:
    """Make the template for ``spec`` on ``body``; ``seed`` drives its variation."""
    params = derive_params(spec, body, seed, config)
    progress(0.1, "garment volume")
    verts, faces = _extract_surface(params, body, config)
    progress(0.3, "cutting openings")
    verts, faces = cut_openings(verts, faces, params, body)
    progress(0.45, "remeshing")
    edge_m = edge_length_for_budget(float(face_areas_m2(verts, faces).sum()), config.vertex_budget)
    reference = _Projector(verts, faces)
    for attempt in range(REMESH_ATTEMPTS):
        # a retry at a slightly different edge length gives the remesher a different, usually clean, start
        out_v, out_f = remesh_open_surface(verts, faces, edge_m * (1.0 + 0.035 * attempt), config.remesh_iterations)
        progress(0.75, "fitting and checks")
        out_v = push_outside(body, out_v, config.min_clearance_m)
        out_v, out_f = repair_small_angles(out_v, out_f, config.min_angle_deg, reference)
        out_v = push_outside(body, out_v, config.min_clearance_m)
        if min_angle_deg(out_v, out_f) >= config.min_angle_deg:
            break
    else:
        raise TemplateError(
            f"template: {params.category} kept a triangle under {config.min_angle_deg} deg after "
            f"{REMESH_ATTEMPTS} remeshing attempts"
        )
    verts, faces = out_v, out_f
    faces = orient_outwards(body, verts, faces)
    openings = label_loops(verts, boundary_loops(faces), params, body)
    if len(verts) > config.vertex_budget:
        raise TemplateError(f"template: {len(verts)} vertices exceed the budget of {config.vertex_budget}")
    return GarmentTemplate(vertices=verts, faces=faces, openings=tuple(openings), params=params)
