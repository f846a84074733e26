"""Sewing: flat panels placed around a body, stitched edges pulled together, welded into one garment, settled.

As in garment CAD: panels start flat (their 2D pattern coordinates lifted into 3D by a placement), weightless
while the stitches close; each frame every stitched vertex pair is drawn a fraction of the way to its midpoint
(a position move, no velocity) and the cloth solver carries the rest of each panel along. Once every pair is
within ``snap_gap_m`` they are closed outright and the pairs are merged into one vertex each and the garment settles under gravity on the body.
The welded mesh keeps each vertex's panel and each face corner's pattern coordinates (a seam vertex has one per
side), so the garment's UVs are the pattern's own charts.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from pipeline.cloth.contact_check import cloth_crosses
from pipeline.cloth.fabrics import Fabric
from pipeline.cloth.piece import piece_from_corners, piece_from_panels
from pipeline.cloth.simulate import ClothSim, Schedule
from pipeline.errors import PipelineError

ProgressFn = Callable[[float, str], None]


class SewingFailed(PipelineError):
    """The stitches did not close within the frames allowed."""

    code = "sewing_failed"


@dataclass(frozen=True)
class Panel:
    name: str
    uv_m: np.ndarray
    """[n, 2] the flat panel's vertices in pattern space (metres; V along the grain)."""
    faces: np.ndarray
    """[t, 3] its triangles, counter-clockwise in UV."""
    start_m: np.ndarray
    """[n, 3] where the panel starts, placed around the body."""


@dataclass(frozen=True)
class Stitch:
    """Vertices ``a`` of panel ``panel_a`` are sewn, in order, to vertices ``b`` of panel ``panel_b``."""

    panel_a: int
    a: np.ndarray
    panel_b: int
    b: np.ndarray


@dataclass(frozen=True)
class SewConfig:
    pull_per_frame: float = 0.25
    """Fraction of each stitched pair's gap closed per frame."""
    weld_gap_m: float = 1.0e-3
    snap_gap_m: float = 0.015
    """Pairs this close are moved together outright: the cloth's own contact thickness (2 x 3 mm) keeps two
    layers' edges from ever meeting under the solver, as a sewing machine's foot would not either."""
    max_sew_frames: int = 120
    settle_frames: int = 24


@dataclass
class SewnGarment:
    vertices_m: np.ndarray
    """[N, 3] the welded, settled garment."""
    faces: np.ndarray
    panel_id: np.ndarray
    """[N] index of the panel each vertex came from (a seam vertex: the first panel of its stitch)."""
    face_uv_m: np.ndarray
    """[T, 3, 2] pattern coordinates of each face corner."""
    max_stitch_gap_m: float
    """Largest stitched-pair distance just before welding."""
    sew_frames: int
    vertex_map: np.ndarray
    """[sum of panel vertices] the welded vertex each panel vertex (panels stacked in order) became."""
    face_panel: np.ndarray | None = None
    """[T] panel each face was cut from."""


def _stack(panels: Sequence[Panel]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    offsets = np.cumsum([0] + [len(p.uv_m) for p in panels])
    start = np.concatenate([p.start_m for p in panels])
    uv = np.concatenate([p.uv_m for p in panels])
    faces = np.concatenate([np.asarray(p.faces) + offsets[i] for i, p in enumerate(panels)])
    panel_id = np.repeat(np.arange(len(panels)), [len(p.uv_m) for p in panels])
    return start, uv, faces, panel_id, offsets


def stitch_pairs(stitches: Sequence[Stitch], offsets: np.ndarray) -> np.ndarray:
    """[P, 2] global vertex pairs of every stitch."""
    pairs = []
    for s in stitches:
        a, b = np.asarray(s.a), np.asarray(s.b)
        if len(a) != len(b):
            raise ValueError(f"stitch between panels {s.panel_a} and {s.panel_b}: {len(a)} vs {len(b)} vertices")
        pairs.append(np.stack([a + offsets[s.panel_a], b + offsets[s.panel_b]], 1))
    return np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)


def _pull(x: np.ndarray, pairs: np.ndarray, fraction: float) -> np.ndarray:
    """Move each stitched vertex toward its partner by ``fraction`` of half their gap (averaged per vertex)."""
    delta = np.zeros_like(x)
    count = np.zeros(len(x))
    half = 0.5 * fraction * (x[pairs[:, 1]] - x[pairs[:, 0]])
    np.add.at(delta, pairs[:, 0], half)
    np.add.at(delta, pairs[:, 1], -half)
    np.add.at(count, pairs.ravel(), 1.0)
    return x + delta / np.maximum(count, 1.0)[:, None]


def weld_pairs(n_vertices: int, pairs: np.ndarray) -> np.ndarray:
    """[N] representative of each vertex once every stitched pair is one vertex (union-find, smallest index wins)."""
    parent = np.arange(n_vertices)

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in pairs:
        ra, rb = root(int(a)), root(int(b))
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return np.array([root(i) for i in range(n_vertices)])


def sew(
    panels: Sequence[Panel],
    stitches: Sequence[Stitch],
    fabric: Fabric,
    body_m: np.ndarray | None = None,
    body_faces: np.ndarray | None = None,
    schedule: Schedule = Schedule(),
    config: SewConfig = SewConfig(),
    progress: ProgressFn | None = None,
) -> SewnGarment:
    """Sew ``panels`` along ``stitches`` around the body (or in empty space when ``body_m`` is None)."""
    report = progress or (lambda fraction, message: None)
    start, uv, faces, panel_id, offsets = _stack(panels)
    pairs = stitch_pairs(stitches, offsets)
    sim = ClothSim(piece_from_panels(start, faces, uv), fabric, body_m, body_faces, schedule)
    sim.set_gravity(False)
    gap = float("inf")
    frame = 0
    for frame in range(1, config.max_sew_frames + 1):
        x = sim.positions()
        gap = float(np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1).max()) if len(pairs) else 0.0
        if gap <= config.weld_gap_m:
            break
        if gap <= config.snap_gap_m:
            sim.set_positions(_pull(x, pairs, 1.0))
            continue
        sim.set_positions(_pull(x, pairs, config.pull_per_frame))
        sim.advance()
        report(0.7 * frame / config.max_sew_frames, "sewing")
    if gap > config.weld_gap_m:
        raise SewingFailed(f"sewing: stitches still {gap * 1000:.1f} mm apart after {config.max_sew_frames} frames")
    welded = weld(sim.positions(), faces, uv, panel_id, pairs)
    settled = settle(welded, fabric, body_m, body_faces, schedule, config.settle_frames, report)
    if body_m is not None and cloth_crosses(settled, welded.faces, np.asarray(body_m), np.asarray(body_faces)):
        # e.g. flat panels closed around the hips with no waistband: the tube slid down through the thighs
        raise SewingFailed("sewing: the settled garment crosses the body (place the panels closer to where they sit)")
    return SewnGarment(settled, welded.faces, welded.panel_id, welded.face_uv_m, gap, frame, welded.vertex_map,
                       welded.face_panel)


@dataclass
class Welded:
    vertices_m: np.ndarray
    faces: np.ndarray
    panel_id: np.ndarray
    face_uv_m: np.ndarray
    vertex_map: np.ndarray
    face_panel: np.ndarray
    """[T] panel each face was cut from (a seam vertex's panel_id names only one of its panels)."""


def weld(x: np.ndarray, faces: np.ndarray, uv: np.ndarray, panel_id: np.ndarray, pairs: np.ndarray) -> Welded:
    rep = weld_pairs(len(x), pairs)
    keep, new_index = np.unique(rep, return_inverse=True)
    merged = np.zeros((len(keep), 3))
    np.add.at(merged, new_index, x)
    merged /= np.bincount(new_index)[:, None]
    welded_faces = new_index[faces]
    # a triangle with two corners on one seam (the fabric of a tuck folded shut) closes to nothing: drop it
    whole = (welded_faces[:, 0] != welded_faces[:, 1]) & (welded_faces[:, 1] != welded_faces[:, 2]) & (
        welded_faces[:, 0] != welded_faces[:, 2])
    return Welded(merged, welded_faces[whole], panel_id[keep], uv[faces][whole], new_index, panel_id[faces[whole, 0]])


def settle(welded: Welded, fabric, body_m, body_faces, schedule, frames: int, report, gravity: bool = True,
           face_stretch_scale: np.ndarray | None = None, face_bend_scale: np.ndarray | None = None) -> np.ndarray:
    """Run the welded garment ``frames`` frames on the body (weightless without ``gravity``); a face's stretch
    and bending stiffness are the fabric's times ``face_stretch_scale`` and ``face_bend_scale`` (default 1)."""
    piece = replace(piece_from_corners(welded.vertices_m, welded.faces, welded.face_uv_m),
                    stretch_scale=face_stretch_scale, bend_scale=face_bend_scale)
    sim = ClothSim(piece, fabric, body_m, body_faces, schedule)
    sim.set_gravity(gravity)
    for k in range(frames):
        sim.advance()
        report(0.7 + 0.3 * (k + 1) / max(frames, 1), "settling")
    return sim.positions()
