"""The Cusick drape test (BS 5058 / ISO 9073-9), simulated: a 30 cm disc of fabric on an 18 cm support disc.

DC% = (S - Ss) / (Sf - Ss) x 100, S the shadow (the draped specimen's area seen from above), Ss the support's and Sf
the flat specimen's area. The textile industry's drape figure, so a fabric's simulated parameters can be checked
against what the same kind of fabric measures on a real drapemeter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.cloth.fabrics import Fabric
from pipeline.cloth.piece import piece_from_surface
from pipeline.cloth.simulate import ClothSim, Schedule

SPECIMEN_RADIUS_M = 0.15
SUPPORT_RADIUS_M = 0.09
SHADOW_CELL_M = 1.0e-3
CUSICK_SCHEDULE = Schedule(fps=30, substeps=15)
"""Calibrated with: at 6 substeps projective dynamics converges too little per step and every fabric reads ~98%."""


@dataclass(frozen=True)
class CusickResult:
    fabric: str
    drape_coefficient_pct: float
    nodes: int
    """Folds around the support (4-8 on real drapemeters)."""
    lowest_m: float
    """How far the specimen's lowest point hangs below the support's top (positive = below)."""
    final_speed_m_s: float
    """Fastest vertex at the end: near zero when the specimen has come to rest."""


def specimen_mesh(rings: int) -> tuple[np.ndarray, np.ndarray]:
    """A flat disc (y = 0) of ``rings`` concentric rings, ring k holding 6k vertices: near-equilateral triangles."""
    points = [np.zeros((1, 2))]
    for k in range(1, rings + 1):
        angle = np.arange(6 * k) * (2 * np.pi / (6 * k))
        points.append(SPECIMEN_RADIUS_M * k / rings * np.stack([np.cos(angle), np.sin(angle)], 1))
    flat = np.concatenate(points)
    from scipy.spatial import Delaunay

    faces = Delaunay(flat).simplices
    e1, e2 = flat[faces[:, 1]] - flat[faces[:, 0]], flat[faces[:, 2]] - flat[faces[:, 0]]
    ccw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] > 0
    faces = np.where(ccw[:, None], faces, faces[:, ::-1])
    # in 3D the disc lies in XZ facing up (+Y): (x, z) = (u, -v) keeps the faces' winding facing +Y
    return np.stack([flat[:, 0], np.zeros(len(flat)), -flat[:, 1]], 1), faces


def support_mesh() -> tuple[np.ndarray, np.ndarray]:
    """The support disc: a closed cylinder whose top face is at y = 0."""
    import trimesh

    cylinder = trimesh.creation.cylinder(radius=SUPPORT_RADIUS_M, height=0.05, sections=96)
    cylinder.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    cylinder.apply_translation([0.0, -0.025, 0.0])
    return np.asarray(cylinder.vertices), np.asarray(cylinder.faces)


def shadow_area_m2(vertices_m: np.ndarray, faces: np.ndarray, cell_m: float = SHADOW_CELL_M) -> float:
    """Area of the union of the triangles seen from above (their XZ projection), rasterised at ``cell_m``."""
    from skimage.draw import polygon

    xz = vertices_m[:, [0, 2]]
    origin = xz.min(0) - 2 * cell_m
    size = np.ceil((xz.max(0) - origin) / cell_m).astype(int) + 3
    grid = np.zeros(size, dtype=bool)
    pix = (xz - origin) / cell_m
    for tri in faces:
        rr, cc = polygon(pix[tri, 0], pix[tri, 1], shape=grid.shape)
        grid[rr, cc] = True
    return float(grid.sum()) * cell_m * cell_m


def count_nodes(vertices_m: np.ndarray, bins: int = 72) -> int:
    """Folds = local maxima of the shadow's outline radius around the centre (smoothed over 15 degrees)."""
    angle = np.arctan2(vertices_m[:, 2], vertices_m[:, 0])
    radius = np.hypot(vertices_m[:, 0], vertices_m[:, 2])
    index = ((angle + np.pi) / (2 * np.pi) * bins).astype(int) % bins
    outline = np.zeros(bins)
    np.maximum.at(outline, index, radius)
    kernel = np.ones(3) / 3
    smooth = np.convolve(np.concatenate([outline[-1:], outline, outline[:1]]), kernel, mode="same")[1:-1]
    peaks = (smooth > np.roll(smooth, 1)) & (smooth >= np.roll(smooth, -1))
    significant = smooth > smooth.min() + 0.1 * (smooth.max() - smooth.min())
    return int((peaks & significant).sum())


def drape_coefficient(
    fabric: Fabric, rings: int = 16, seconds: float = 2.0, schedule: Schedule = CUSICK_SCHEDULE, seed: int = 0
) -> CusickResult:
    """Lay the specimen flat on the support, let it fall for ``seconds``, measure its shadow."""
    vertices, faces = specimen_mesh(rings)
    rng = np.random.default_rng(seed)
    # a real specimen is never perfectly flat: a sub-millimetre ripple lets the folds choose where to form
    start = vertices + np.array([0.0, schedule.contact_radius_m + 1e-3, 0.0])
    start[:, 1] += rng.normal(0.0, 2e-4, len(start)) * (np.hypot(start[:, 0], start[:, 2]) > SUPPORT_RADIUS_M)
    support_v, support_f = support_mesh()
    sim = ClothSim(piece_from_surface(vertices, faces), fabric, support_v, support_f, schedule)
    for _ in range(int(round(seconds * schedule.fps))):
        sim.advance()
    draped = sim.positions()
    ss = np.pi * SUPPORT_RADIUS_M**2
    sf = np.pi * SPECIMEN_RADIUS_M**2
    dc = (shadow_area_m2(draped, faces) - ss) / (sf - ss) * 100.0
    return CusickResult(
        fabric=fabric.name,
        drape_coefficient_pct=round(float(dc), 2),
        nodes=count_nodes(draped),
        lowest_m=round(float(-draped[:, 1].min()), 4),
        final_speed_m_s=round(float(np.linalg.norm(sim.velocities(), axis=1).max()), 4),
    )
