"""Phong tessellation: points of a triangle mesh lifted onto the smooth surface its corner normals describe.

A sewn template is a few thousand flat facets sampling a cloth surface that is smooth between them; a point on a
facet is lifted towards the tangent planes at the facet's corners (Boubekeur and Alexa 2008). With the shape
factor 1/2 the lift is exact to second order on a circular arc (a sleeve's or a leg's cross-section): the
midpoint of a chord spanning ``t`` radians rises ``R t^2 / 8``, the arc's own sagitta. Corners split by a crease
(``corner_normals``) keep a crease sharp: both of its sides lift within their own planes.
"""

from __future__ import annotations

import gpytoolbox
import numpy as np

from pipeline.geometry.normals import corner_normals

CIRCLE_SHAPE_FACTOR = 0.5
"""Phong's shape factor that lifts a chord's midpoint onto a circular arc (to second order); its paper's 3/4
bulges a cylinder's facets outward by half a sagitta."""
CREASE_DEG = 60.0
"""Faces turning more than this at a vertex meet at a crease (a pleat's fold, a button's rim, a hem's turn): a
tight sleeve's facets turn 20-25 deg at a draft template's edges and are smoothed."""


def lifted_onto_smooth_surface(points_m: np.ndarray, vertices_m: np.ndarray, faces: np.ndarray,
                               crease_deg: float = CREASE_DEG,
                               shape_factor: float = CIRCLE_SHAPE_FACTOR) -> np.ndarray:
    """``[N, 3]`` points lying on the mesh's facets (``[N, 3]``, metres), each moved onto the Phong surface of
    the facet it lies on; the mesh's vertices themselves stay where they are."""
    v = np.ascontiguousarray(vertices_m, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    points = np.ascontiguousarray(points_m, dtype=np.float64)
    _, face_index, bary = gpytoolbox.squared_distance(points, v, f, use_cpp=True)
    corners = v[f[face_index]]
    normals = corner_normals(v, f, crease_deg)[face_index]
    on_facet = np.einsum("nk,nkd->nd", bary, corners)
    towards_planes = ((corners - on_facet[:, None, :]) * normals).sum(-1, keepdims=True) * normals
    return on_facet + shape_factor * np.einsum("nk,nkd->nd", bary, towards_planes)
