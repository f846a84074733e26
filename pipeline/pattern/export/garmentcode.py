"""``pattern.json``: the pattern in GarmentCode's specification layout, so pygarment (and the tools built on it:
its box-mesh simulator, the datasets' loaders) read it as one of theirs.

Layout, as pygarment 2.0's ``pattern.core.BasicPattern`` reads it (and ``garmentcode.panel.Panel.assembly`` writes it):

- ``pattern.panels[name]``: ``vertices`` [[x, y], ...] in centimetres (``properties.units_in_meter`` = 100),
  ``edges`` [{"endpoints": [i, j], "curvature": {"type": "quadratic" | "cubic", "params": [[s, t], ...]},
  "label": ...}], ``translation`` [x, y, z] cm and ``rotation`` [rx, ry, rz] degrees. A panel point p lands in
  3D at ``R @ [p.x, p.y, 0] + translation`` with ``R = Rz(rz) @ Ry(ry) @ Rx(rx)`` (pygarment's
  ``rotation.euler_xyz_to_R``, Maya's xyz order, which its loader and box-mesh generator both use).
- a curvature control point is relative to its edge (``properties.curvature_coords`` = "relative"): ``s`` along
  the edge from start (0) to end (1), ``t`` across it, towards the left of the edge direction, both in edge
  lengths (pygarment ``pattern.utils.rel_to_abs_2d``).
- ``pattern.stitches``: [[{"panel", "edge"}, {"panel", "edge"}], ...]; a third item ``"right_wrong"`` marks a stitch
  whose edges meet start to start (our ``PatternStitch.reverse`` False); the default meets a's start with b's end.
- ``pattern.panel_order``: panel names; ``properties.normalized_edge_loops`` True (our outlines already run
  counter-clockwise, so the loader keeps our edge indices, which the stitches name).

Our own extras live under the top-level key ``garmentdreamer``, which pygarment carries along untouched: garment
kind, design, measurements, opening labels, stitch orientation and gathers, pockets sewn onto interior lines
(``sewn_on``, ``pocket_sites``), pleats (``folds``, with their fold and placement lines), buttons and buttonholes,
and each edge's seam allowance (GarmentCode's panels are net: its edges are stitch lines).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from pipeline.errors import InvalidInput
from pipeline.pattern.export.allowance import seam_allowances_mm
from pipeline.pattern.export.marks import buttonhole_length_m, pleat_lines_m
from pipeline.pattern.model import Button, Fold, Pattern, PatternPanel

CM_PER_M = 100.0
EXTRAS_KEY = "garmentdreamer"
FLAT_GAP_CM = 10.0
"""Space between panels laid out flat side by side (no placements given)."""

PanelPoints = tuple[np.ndarray, np.ndarray]
"""(uv_m [n, 2] pattern-space points of one panel, xyz_m [n, 3] where they sit in 3D)."""


def check_pattern(pattern: Pattern) -> None:
    """Refuse what no writer can draw: no panels, duplicate names, an outline that is not one closed loop of its
    corners, coordinates that are not finite numbers, stitches naming edges that do not exist."""
    if not pattern.panels:
        raise InvalidInput(f"pattern: expected at least one panel, {pattern.kind!r} has none", field="pattern")
    names = [p.name for p in pattern.panels]
    if len(set(names)) != len(names) or not all(names):
        raise InvalidInput(f"pattern: panel names must be unique and non-empty, got {names}", field="pattern")
    for panel in pattern.panels:
        corners = np.asarray(panel.corners_m, dtype=np.float64)
        where = f"pattern: panel {panel.name!r}"
        if corners.ndim != 2 or corners.shape[1] != 2 or len(corners) < 3 or not np.isfinite(corners).all():
            raise InvalidInput(f"{where}: expected corners_m as [n >= 3, 2] finite metres, got shape {corners.shape}",
                               field="pattern")
        if len(panel.edges) != len(corners):
            raise InvalidInput(f"{where}: expected one edge per corner ({len(corners)}), got {len(panel.edges)}",
                               field="pattern")
        for i, edge in enumerate(panel.edges):
            following = panel.edges[(i + 1) % len(panel.edges)]
            if not (0 <= edge.start < len(corners) and 0 <= edge.end < len(corners)) or edge.end != following.start:
                raise InvalidInput(f"{where}: edge {i} ({edge.start} -> {edge.end}) does not chain into edge "
                                   f"{(i + 1) % len(panel.edges)} ({following.start} -> ...): the outline must be "
                                   "one closed loop", field="pattern")
            if len(edge.control_m) > 2 or not np.isfinite(np.asarray(edge.control_m, dtype=np.float64)).all():
                raise InvalidInput(f"{where}: edge {i} expected 0, 1 or 2 finite control points, got "
                                   f"{edge.control_m!r}", field="pattern")
    for stitch in pattern.stitches:
        for ref in (stitch.a, stitch.b):
            if ref.line and ref.panel in names:
                try:
                    pattern.panel(ref.panel).line(ref.line)
                except KeyError:
                    raise InvalidInput(f"pattern: a stitch names interior line {ref.line!r} of panel {ref.panel!r}, "
                                       "which does not exist", field="pattern") from None
                continue
            if ref.panel not in names or not 0 <= ref.edge < len(pattern.panel(ref.panel).edges):
                raise InvalidInput(f"pattern: a stitch names edge {ref.edge} of panel {ref.panel!r}, which does not "
                                   "exist", field="pattern")


def rigid_frame(uv_m: np.ndarray, xyz_m: np.ndarray) -> tuple[list[float], list[float]]:
    """The rigid placement of a flat panel that best maps its pattern points onto 3D points (Kabsch / Wahba, by
    scipy's ``Rotation.align_vectors``), in GarmentCode's convention.

    Args:
        uv_m: [n, 2] points in the panel's pattern space (metres), n >= 3 and not all on one line.
        xyz_m: [n, 3] the same points placed in 3D (metres, e.g. the panel's vertices after placement).

    Returns:
        (translation_cm [3], rotation_deg [3]) such that ``Rz @ Ry @ Rx @ [u, v, 0] * 100 + translation_cm`` is the
        least-squares fit of ``xyz_m * 100`` (pygarment's ``euler_xyz_to_R``; scipy's extrinsic "xyz").
    """
    uv = np.asarray(uv_m, dtype=np.float64)
    xyz = np.asarray(xyz_m, dtype=np.float64)
    if uv.ndim != 2 or uv.shape[1] != 2:
        raise InvalidInput(f"uv_m: expected an [n, 2] array, got shape {uv.shape}", field="uv_m")
    if xyz.shape != (uv.shape[0], 3):
        raise InvalidInput(f"xyz_m: expected an [{uv.shape[0]}, 3] array (one 3D point per uv), got shape "
                           f"{xyz.shape}", field="xyz_m")
    if not (np.isfinite(uv).all() and np.isfinite(xyz).all()):
        raise InvalidInput("uv_m / xyz_m: expected finite numbers", field="uv_m")
    flat = np.concatenate([uv, np.zeros((len(uv), 1))], axis=1)
    flat_c = flat - flat.mean(axis=0)
    if len(uv) < 3 or np.linalg.matrix_rank(flat_c[:, :2], tol=1e-9) < 2:
        raise InvalidInput("uv_m: expected at least 3 points not all on one line (a rotation needs them)",
                           field="uv_m")
    xyz_c = xyz - xyz.mean(axis=0)
    rotation, _ = Rotation.align_vectors(xyz_c, flat_c)
    translation_m = xyz.mean(axis=0) - rotation.apply(flat.mean(axis=0))
    euler = rotation.as_euler("xyz", degrees=True)  # extrinsic x, y, z: the matrix Rz @ Ry @ Rx
    return (translation_m * CM_PER_M).tolist(), euler.tolist()


def frame_rms_cm(uv_m: np.ndarray, xyz_m: np.ndarray, translation_cm: list[float], rotation_deg: list[float]) -> float:
    """Root-mean-square distance (cm) between the 3D points and the flat panel under the frame: 0 for a panel that
    was placed rigidly, the panel's bend for one wrapped around the body (GarmentCode's frames are rigid)."""
    flat_cm = np.c_[np.asarray(uv_m, dtype=np.float64), np.zeros(len(uv_m))] * CM_PER_M
    placed = Rotation.from_euler("xyz", rotation_deg, degrees=True).apply(flat_cm) + np.asarray(translation_cm)
    return float(np.sqrt(np.mean(np.sum((placed - np.asarray(xyz_m) * CM_PER_M) ** 2, axis=1))))


def relative_control(start: np.ndarray, end: np.ndarray, control: np.ndarray) -> list[float]:
    """An absolute control point in the edge's own frame (GarmentCode's relative curvature coordinates)."""
    edge = end - start
    length_sq = float(edge @ edge)
    if length_sq == 0.0:
        raise InvalidInput("pattern: an edge with a control point has coinciding ends", field="pattern")
    left = np.array([-edge[1], edge[0]])
    offset = control - start
    return [float(offset @ edge / length_sq), float(offset @ left / length_sq)]


def panel_spec(panel: PatternPanel, translation_cm: list[float], rotation_deg: list[float]) -> dict[str, Any]:
    """One panel in GarmentCode's layout (vertices in cm)."""
    corners_cm = np.asarray(panel.corners_m, dtype=np.float64) * CM_PER_M
    edges = []
    for edge in panel.edges:
        spec: dict[str, Any] = {"endpoints": [int(edge.start), int(edge.end)]}
        if edge.control_m:
            start, end = corners_cm[edge.start], corners_cm[edge.end]
            params = [relative_control(start, end, np.asarray(c, dtype=np.float64) * CM_PER_M)
                      for c in edge.control_m]
            spec["curvature"] = {"type": "quadratic" if len(params) == 1 else "cubic", "params": params}
        if edge.label:
            spec["label"] = edge.label
        edges.append(spec)
    return {"translation": [float(x) for x in translation_cm], "rotation": [float(x) for x in rotation_deg],
            "vertices": corners_cm.tolist(), "edges": edges}


def fold_spec(fold: Fold) -> dict[str, Any]:
    """A pleat: the folded-under span and where it is creased and laid (``marks.pleat_lines_m``), cm."""
    fold_us, place_us, _ = pleat_lines_m(fold)
    return {"u_from_cm": fold.u_from_m * CM_PER_M, "u_to_cm": fold.u_to_m * CM_PER_M, "kind": fold.kind,
            "fold_u_cm": [u * CM_PER_M for u in fold_us], "placement_u_cm": [u * CM_PER_M for u in place_us]}


def button_spec(button: Button) -> dict[str, Any]:
    """A button on its panel (cm) with the buttonhole that takes it (mm, along the row of buttons)."""
    return {"u_cm": button.u_m * CM_PER_M, "v_cm": button.v_m * CM_PER_M, "diameter_mm": 2000 * button.radius_m,
            "thickness_mm": 1000 * button.thickness_m, "buttonhole_mm": 1000 * buttonhole_length_m(button)}


def flat_frames(pattern: Pattern) -> dict[str, tuple[list[float], list[float]]]:
    """Panels side by side along X in the Z = 0 plane, unrotated, ``FLAT_GAP_CM`` apart, bottoms at Y = 0."""
    frames = {}
    x_cm = 0.0
    for panel in pattern.panels:
        outline_cm = panel.outline() * CM_PER_M
        low, high = outline_cm.min(axis=0), outline_cm.max(axis=0)
        frames[panel.name] = ([x_cm - float(low[0]) + 0.0, 0.0 - float(low[1]), 0.0], [0.0, 0.0, 0.0])
        x_cm += float(high[0] - low[0]) + FLAT_GAP_CM
    return frames


def garmentcode_spec(pattern: Pattern, placements: Mapping[str, PanelPoints] | None = None) -> dict[str, Any]:
    """The whole specification dict. ``placements`` maps panel names to (uv_m, xyz_m) point pairs; each named
    panel gets the rigid frame that fits them (``rigid_frame``), every other panel its flat side-by-side spot."""
    check_pattern(pattern)
    names = [p.name for p in pattern.panels]
    unknown = sorted(set(placements or {}) - set(names))
    if unknown:
        raise InvalidInput(f"placements: no panel named {unknown[0]!r} in pattern {pattern.kind!r} "
                           f"(panels: {', '.join(names)})", field="placements")
    frames = flat_frames(pattern)
    rms_cm = {}
    for name, (uv_m, xyz_m) in (placements or {}).items():
        frames[name] = rigid_frame(uv_m, xyz_m)
        rms_cm[name] = frame_rms_cm(uv_m, xyz_m, *frames[name])
    stitches, sewn_on = [], []
    for stitch in pattern.stitches:
        if stitch.b.line:
            # GarmentCode's stitches join outline edges only: a pocket sewn onto a panel's inside is kept here,
            # its line in the host panel's own centimetres
            start, end = pattern.panel(stitch.b.panel).line(stitch.b.line)
            sewn_on.append({"panel": stitch.a.panel, "edge": int(stitch.a.edge), "onto": stitch.b.panel,
                            "line": stitch.b.line, "line_cm": [(start * CM_PER_M).tolist(), (end * CM_PER_M).tolist()],
                            "side": "under" if stitch.b.under else "outside"})
            continue
        pair: list[Any] = [{"panel": stitch.a.panel, "edge": int(stitch.a.edge)},
                           {"panel": stitch.b.panel, "edge": int(stitch.b.edge)}]
        if not stitch.reverse:
            pair.append("right_wrong")
        stitches.append(pair)
    extras = {
        "kind": pattern.kind,
        "design": pattern.design,
        "measurements_m": pattern.measurements,
        "openings": [{"panel": panel, "edge": edge, "label": label} for panel, edge, label in pattern.opening_edges()],
        "folds": {p.name: [fold_spec(f) for f in p.folds] for p in pattern.panels if p.folds},
        "buttons": {p.name: [button_spec(b) for b in p.buttons] for p in pattern.panels if p.buttons},
        "pocket_sites": {p.name: [{"name": site.name, "line_cm": (np.asarray(site.corners_m) * CM_PER_M).tolist(),
                                   "region_cm": (np.asarray(site.region_m) * CM_PER_M).tolist(),
                                   "open_lines": list(site.open_lines)}
                                  for site in p.sites] for p in pattern.panels if p.sites},
        "seam_allowance_mm": {name: list(mm) for name, mm in seam_allowances_mm(pattern).items()},
        "placements": {p.name: {"kind": p.placement.kind, "params": p.placement.params} for p in pattern.panels},
        "stitch_reverse": [bool(s.reverse) for s in pattern.stitches if not s.b.line],
        "stitch_gather": [float(s.gather) for s in pattern.stitches if not s.b.line],
        "sewn_on": sewn_on,
        "frame_rms_cm": rms_cm,
        "grain": "panel +y (pattern V) runs along the warp",
    }
    return {
        "pattern": {
            "panels": {p.name: panel_spec(p, *frames[p.name]) for p in pattern.panels},
            "stitches": stitches,
            "panel_order": names,
        },
        "parameters": {},
        "parameter_order": [],
        "properties": {
            "curvature_coords": "relative",
            "normalize_panel_translation": False,
            "normalized_edge_loops": True,
            "units_in_meter": 100,
        },
        EXTRAS_KEY: extras,
    }


def write_pattern_json(pattern: Pattern, path: str | Path,
                       placements: Mapping[str, PanelPoints] | None = None) -> Path:
    """Write ``garmentcode_spec`` to ``path`` (UTF-8, indented)."""
    path = Path(path)
    spec = garmentcode_spec(pattern, placements)
    path.write_text(json.dumps(spec, indent=2, default=_jsonable) + "\n", encoding="utf-8")
    return path


def _jsonable(value: Any) -> Any:
    """numpy scalars and arrays in design / measurements / placement params."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple | set):
        return list(value)
    raise TypeError(f"pattern.json: cannot write a {type(value).__name__}")
