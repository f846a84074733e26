"""Front closures: a button placket (full length for a shirt, a short one at the neck for a polo), buttons, and a
zip.

A buttoned front's two fronts overlap by the placket's width; sewn, buttoned up, that overlap is the placket: its
own strip panel the overlap's width on the centre front, sewn to both fronts, so the front is closed and the
shirt's openings are the hem and the neck, as a buttoned shirt's are. A polo's placket stops part way down; below
it the fronts are sewn to each other.

Buttons are real geometry: each is a disc in the placket's mesh (a centre vertex and a rim ring the mesher keeps),
raised off the settled cloth by the button's thickness. A separate disc mesh welded on would be a second piece or
a non-manifold join; a disc of the placket's own vertices keeps the garment one manifold piece and shows in the
mesh. A zip is a stitched centre-front seam (the fronts sewn edge to edge) whose seam vertices stand out by the
zip's thickness as a ridge.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pipeline.pattern.library.common import mirrored, panel, split_at_u, stitch
from pipeline.pattern.library.tops import BodiceCut, bodice_panel
from pipeline.pattern.model import Button, PatternPanel, PatternStitch, Placement

PLACKET_WIDTH_M = 0.032
"""A shirt's button stand (the two fronts' overlap)."""
PLACKET_MESH_SCALE = 0.5
"""The placket is meshed at half the garment's edge length, so its buttons' rims have room."""
DOUBLE_BREASTED_OVERLAP_M = 0.10
"""A double-breasted front's overlap (10 cm: the placket strip on the centre front, a coat's
is 10-15 cm; the strip stops at the neckline's point 5 cm off the centre, inside every neckline's half width)."""
DOUBLE_BREASTED_ROW_U_M = 0.03
"""Its two rows of buttons, this far either side of the centre front."""
DOUBLE_BREASTED_SPAN_M = 0.3
"""The rows run at most this far down from the top button (chest to waist, not to a coat's hem)."""
POLO_PLACKET_M = 0.14
"""A polo's placket length below the neck."""
ZIP_RIDGE_M = 0.003
"""How far a zip's teeth stand off the centre-front seam."""


def _neck_to(front: PatternPanel, u_cut_m: float):
    """The +U neck edge of a whole front cut where it reaches ``u_cut_m``: (controls, end point)."""
    head, point, _ = split_at_u(front, "neck_p", u_cut_m)
    return head, point


def placket_fronts(cut: BodiceCut, width_m: float = PLACKET_WIDTH_M, bottom_y_m: float | None = None,
                   buttons: int = 0, double_breasted: bool = False) -> tuple[PatternPanel, PatternPanel, PatternPanel]:
    """(front_p, placket, front_m): the fronts stop half the placket's width short of the centre front above
    ``bottom_y_m`` (the hem when None: a shirt) and are sewn to each other below it (a polo); ``buttons`` evenly
    spaced on the placket's centre line, or, ``double_breasted``, half of them in each of two rows
    ``DOUBLE_BREASTED_ROW_U_M`` off it, from the chest down at most ``DOUBLE_BREASTED_SPAN_M``."""
    whole = bodice_panel("front", cut, True)
    c = whole.corners_m
    w = 0.5 * width_m
    ctrl, (u_cut, y_cut) = _neck_to(whole, w)
    y_hem = float(c[0][1])
    full = bottom_y_m is None
    y_pb = y_hem if full else float(bottom_y_m)
    edges_of = {e.label: e for e in whole.edges}
    corners = [(w if full else 0.0, y_hem), tuple(c[1]), tuple(c[2]), tuple(c[3]), tuple(c[4]), (u_cut, y_cut),
               (w, y_pb)]
    labels = ["hem", "side_p", "armhole_p", "shoulder_p", "neck_p", "placket_p"]
    if not full:
        corners.append((0.0, y_pb))
        labels += ["jog_p", "cf_low"]
    else:
        corners = corners[:-1]
    controls = {2: edges_of["armhole_p"].control_m, 4: ctrl}
    params = dict(whole.placement.params)
    theta0, theta1 = params["arc"]
    mid = 0.5 * (theta0 + theta1)
    # the placket takes its share of the front's arc at the centre
    half_arc = abs(theta1 - theta0) * w / max(float(c[1][0] - c[0][0]), 1e-6)
    front_p = panel("front_l", corners, labels, Placement("torso", dict(params, arc=(mid - half_arc, theta1))),
                    {k: v for k, v in controls.items() if v})
    front_m = mirrored(front_p, "front_r")
    front_m = replace(front_m, edges=tuple(replace(e, label=e.label.replace("_p", "_m")) for e in front_m.edges),
                      placement=Placement("torso", dict(params, arc=(theta0, mid + half_arc))))
    if full:
        p_corners, p_labels = [(-w, y_pb), (w, y_pb)], ["hem"]
    else:
        p_corners, p_labels = [(-w, y_pb), (0.0, y_pb), (w, y_pb)], ["bottom_m", "bottom_p"]
    p_corners += [(w, y_cut), (-w, y_cut)]
    p_labels += ["edge_p", "neck", "edge_m"]
    top, low = y_cut - 0.025, (y_hem + 0.09) if full else (y_pb + 0.02)
    at = button_positions(y_cut - 0.05 if double_breasted else top, low, buttons, double_breasted)
    # a polo's placket starts above the armholes: its rows take their width from its own lowest row
    placket = panel("placket", p_corners, p_labels,
                    Placement("torso", dict(params, arc=(mid + half_arc, mid - half_arc),
                                            top_v_m=max(params["top_v_m"], y_pb))))
    # a wide double-breasted strip has room for its rims at the garment's own edge length
    placket = replace(placket, buttons=tuple(Button(u, y) for u, y in at),
                      mesh_scale=1.0 if double_breasted else PLACKET_MESH_SCALE)
    return front_p, placket, front_m


def button_positions(top_m: float, low_m: float, buttons: int, double_breasted: bool) -> list[tuple[float, float]]:
    """Pattern (U, V) of ``buttons`` on a placket centred on U = 0: evenly spaced from ``top_m`` down to ``low_m`` on
    the centre line, or, ``double_breasted``, in pairs ``DOUBLE_BREASTED_ROW_U_M`` either side of it, the rows from
    ``top_m`` down at most ``DOUBLE_BREASTED_SPAN_M``."""
    if double_breasted:
        low_m = max(low_m, top_m - DOUBLE_BREASTED_SPAN_M)
        rows = np.linspace(top_m, low_m, buttons // 2) if buttons > 2 else [top_m] * (buttons // 2)
        return [(u, float(y)) for y in rows for u in (-DOUBLE_BREASTED_ROW_U_M, DOUBLE_BREASTED_ROW_U_M)]
    return [(0.0, float(y)) for y in (np.linspace(top_m, low_m, buttons) if buttons > 1 else [top_m] * buttons)]


def placket_stitches(front_p: PatternPanel, placket: PatternPanel, front_m: PatternPanel) -> tuple[PatternStitch, ...]:
    out = [stitch(front_p, "placket_p", placket, "edge_p"), stitch(front_m, "placket_m", placket, "edge_m")]
    if any(e.label == "cf_low" for e in front_p.edges):
        out += [stitch(front_p, "jog_p", placket, "bottom_p"), stitch(front_m, "jog_m", placket, "bottom_m"),
                stitch(front_p, "cf_low", front_m, "cf_low")]
    return tuple(out)


def zip_stitch(front_p: PatternPanel, front_m: PatternPanel) -> PatternStitch:
    """The zip closed: the two fronts' centre-front edges sewn edge to edge, the seam standing out as teeth."""
    return replace(stitch(front_p, "front", front_m, "front"), ridge_m=ZIP_RIDGE_M)


def _outward(body, vertices: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """``normals`` flipped where they point into the body."""
    query = body.distance_query()
    ahead = query.signed_distance(vertices + 0.003 * normals)
    behind = query.signed_distance(vertices - 0.003 * normals)
    return np.where((ahead >= behind)[:, None], normals, -normals)


def raise_buttons(body, vertices: np.ndarray, faces: np.ndarray, pattern, meshes, vertex_map: np.ndarray) -> np.ndarray:
    """Each button's centre and rim moved off the settled cloth along the cloth's outward normal at the centre
    by the button's thickness: a flat disc standing on the placket."""
    from pipeline.geometry.normals import vertex_normals

    v = np.array(vertices, dtype=np.float64)
    normals = vertex_normals(v, faces)
    offsets = np.cumsum([0] + [len(m.uv_m) for m in meshes])
    for i, (p, mesh) in enumerate(zip(pattern.panels, meshes)):
        for button, local in zip(p.buttons, mesh.button_vertices):
            ids = vertex_map[offsets[i] + local]
            n = _outward(body, v[ids[:1]], normals[ids[:1]])[0]
            v[ids] += button.thickness_m * n
    return v


def raise_closures(body, vertices: np.ndarray, faces: np.ndarray, pattern, meshes, vertex_map: np.ndarray) -> np.ndarray:
    """The buttons raised (raise_buttons) and every ridged seam's vertices moved out along the cloth's outward
    normal by its ``ridge_m`` (a zip's teeth). Unchanged when the pattern has neither."""
    from pipeline.geometry.normals import vertex_normals

    v = raise_buttons(body, vertices, faces, pattern, meshes, vertex_map)
    offsets = np.cumsum([0] + [len(m.uv_m) for m in meshes])
    for s in pattern.stitches:
        if s.ridge_m <= 0.0:
            continue
        i = pattern.panel_index(s.a.panel)
        seam = np.unique(vertex_map[offsets[i] + meshes[i].edge_vertices[s.a.edge]])
        n = _outward(body, v[seam], vertex_normals(v, faces)[seam])
        v[seam] += s.ridge_m * n
    return v
