"""A pattern made into a garment: panels meshed, placed around the body, sewn and settled by the cloth engine,
welded into one mesh whose boundary loops are labelled from the pattern's opening edges."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from pipeline.cloth.fabrics import Fabric
from pipeline.cloth.contact_check import cloth_crosses
from pipeline.cloth.sew import Panel, SewingFailed, SewnGarment, Stitch, _stack, settle, stitch_pairs, weld
from pipeline.cloth.simulate import Schedule
from pipeline.pattern.mesh import PanelMesh, mesh_pattern
from pipeline.pattern.model import Pattern
from pipeline.pattern.place import place_panels
from pipeline.pattern.relax import relax_thin_triangles

SEW_SCHEDULE = Schedule(fps=24.0, substeps=4, iterations=12, linear_iterations=5)
"""The drape's schedule: sewing and settling behave as the garment will later."""


@dataclass
class SewnPattern:
    garment: SewnGarment
    meshes: list[PanelMesh]
    placed_m: list[np.ndarray]
    """Per panel, its start positions (for the pattern file's panel placements)."""
    openings: list[tuple[str, np.ndarray]]
    """(label, vertex loop) of every boundary loop of the welded mesh."""
    edge_len_m: float


BODY_MIN_RADIUS_M = 0.025
"""Tightest convex curvature radius of the body a garment rests on (shoulder tips, the bust)."""


def final_clearance_m(edge_len_m: float, least_m: float) -> float:
    """How far every garment vertex must end from the full body so no body bump rises through a triangle: the
    bump under an edge of length L on a radius-R body is L^2 / 8R high (plus a millimetre)."""
    from pipeline.cloth.contact_check import bump_clearance_m

    return max(least_m, bump_clearance_m(edge_len_m, BODY_MIN_RADIUS_M))


INTERFACED_STRETCH_SCALE = 10.0
"""A waistband's stretch stiffness over its fabric's: bands are interfaced so they hold their girth. With the
fabric's own, the band of a full maxi skirt stretched over the hips (28% past its cut) under the skirt's weight
and the skirt slid to the floor."""


def interfacing_scale(pattern: Pattern) -> np.ndarray:
    """[panels] stretch stiffness multiple per panel: ``INTERFACED_STRETCH_SCALE`` for waistbands and panels
    placed ``interfaced`` (a halter's strap, pipeline.pattern.library.halter), a ``lined`` panel's own multiple
    (a halter's front: two layers) or a ``stretch_scale`` panel's (an off-shoulder neckline's elastic casing,
    pipeline.pattern.library.offshoulder), else 1."""
    def scale(params: dict) -> float:
        if params.get("ring") == "band" or params.get("interfaced"):
            return INTERFACED_STRETCH_SCALE
        return params.get("lined", params.get("stretch_scale", 1.0))

    return np.array([scale(p.placement.params) for p in pattern.panels])


CREASE_BEND_SCALE = 0.02
"""Bending stiffness of a turned-back panel's crease (its triangles along the seam it turns over) over the
fabric's: pressed, a lapel's roll line and a fall collar's fold hold the angle they were laid at. With the
fabric's own, the solver's flat rest shape sprang the lapels open over the chest and stood the collar up round
the neck in the weightless relax."""


def turned_panels(pattern: Pattern) -> list[int]:
    """Indices of the panels laid turned back over the panel they are sewn to (pipeline.pattern.turn)."""
    return [i for i, p in enumerate(pattern.panels) if p.placement.kind in ("lapel", "fall")]


def crease_scale(pattern: Pattern, meshes: list[PanelMesh], vertex_map: np.ndarray, faces: np.ndarray,
                 face_panel: np.ndarray) -> np.ndarray | None:
    """[T] bending multiple per welded face: ``CREASE_BEND_SCALE`` on a turned-back panel's faces that touch its
    seam (``join`` edges), else 1; None when the pattern turns nothing back."""
    turned = turned_panels(pattern)
    if not turned:
        return None
    offsets = np.cumsum([0] + [len(m.uv_m) for m in meshes])
    seam = [vertex_map[offsets[i] + meshes[i].edge_vertices[k]] for i in turned
            for k, e in enumerate(pattern.panels[i].edges) if e.label.startswith("join")]
    crease = np.isin(faces, np.concatenate(seam)).any(axis=1) & np.isin(face_panel, turned)
    return np.where(crease, CREASE_BEND_SCALE, 1.0)


LIFT_STEPS = (1.0, 2.0, 3.0)
"""Multiples of the final clearance tried in turn until the garment no longer crosses the full body."""


def faces_through_body(body, vertices_m: np.ndarray, faces: np.ndarray, reach_m: float) -> np.ndarray:
    """The garment faces (with a corner within ``reach_m`` of the body) that cross the body: one of their edges
    passes through a body triangle or a body edge through them, as ipctk's test (``cloth_crosses``) finds them.
    Exact, not sampled: a 3 cm edge over a wrist, its ends 5 mm off the skin, dipped 0.02 mm into it between
    samples a tenth of the edge apart (hoodie seed 1), as did a strap's triangle over the shoulder (overalls seed
    2), and a sampled search then found nothing to lift locally."""
    from pipeline.geometry.intersections import crossing_pairs_between

    d = body.distance_query().signed_distance(vertices_m)
    candidates = np.flatnonzero(d[faces].min(axis=1) < reach_m)
    pairs = crossing_pairs_between(vertices_m, faces[candidates], body.vertices, body.faces)
    return np.unique(candidates[pairs[:, 0]])


def lift_off_body(body, vertices_m: np.ndarray, faces: np.ndarray, clearance_m: float) -> np.ndarray:
    """The settled garment with every vertex nearer the full body than the clearance moved out to it. Where a
    coarse triangle still passes through a thin or sharp part of the body (a heel under a trouser hem), the
    larger clearances are tried first only round the faces that cross it, then on the whole
    garment: a whole-garment lift moves the inner of two layers (a pocket's host, a wrap's underlap) out through
    the outer one. Raises SewingFailed if none clears."""
    from pipeline.template.fitting import push_outside

    lifted = push_outside(body, vertices_m, clearance_m, rounds=8)
    if not cloth_crosses(lifted, faces, body.vertices, body.faces):
        return lifted
    local = lifted.copy()
    for step in LIFT_STEPS[1:]:
        crossing = faces_through_body(body, local, faces, step * clearance_m + edge_length_reach(local, faces))
        if len(crossing) == 0:
            break
        # the crossing faces' corners and two rings round them, so the bump is lifted with its slope
        near = np.unique(faces[crossing])
        for _ in range(2):
            near = np.unique(faces[np.isin(faces, near).any(axis=1)])
        moved = push_outside(body, local[near], step * clearance_m, rounds=8)
        before = local.copy()
        local[near] = moved
        if not cloth_crosses(local, faces, body.vertices, body.faces):
            return local
        # lifted alone, an inner layer can pass out through the cloth lying on it (a bodice's shoulder under a
        # fall collar): carry the layers over the lifted cloth out with it
        carried = carry_outer_layers(body, before, near, moved)
        if not cloth_crosses(carried, faces, body.vertices, body.faces):
            return carried
    for step in LIFT_STEPS[1:]:
        lifted = push_outside(body, vertices_m, step * clearance_m, rounds=8)
        if not cloth_crosses(lifted, faces, body.vertices, body.faces):
            return lifted
    off_mm = LIFT_STEPS[-1] * clearance_m * 1000
    raise SewingFailed(f"sewing: the settled garment crosses the body or itself even {off_mm:.0f} mm off the body "
                       f"({_what_crosses(body, lifted, faces)})")


LAYER_REACH_M = 0.02
"""Cloth within this of a lifted vertex and farther from the body than it is a layer over it (carry_outer_layers)."""


def carry_outer_layers(body, vertices_m: np.ndarray, lifted: np.ndarray, lifted_to_m: np.ndarray) -> np.ndarray:
    """``vertices_m`` with the vertices ``lifted`` moved to ``lifted_to_m``, and every other vertex within
    ``LAYER_REACH_M`` of a lifted one and farther from the body than it moved by the same amount: the layers lying on
    the lifted cloth stay on top of it."""
    from scipy.spatial import cKDTree

    out = np.array(vertices_m, dtype=np.float64)
    out[lifted] = lifted_to_m
    delta = lifted_to_m - vertices_m[lifted]
    others = np.setdiff1d(np.arange(len(vertices_m)), lifted)
    dist, k = cKDTree(vertices_m[lifted]).query(vertices_m[others], distance_upper_bound=LAYER_REACH_M)
    hit = np.isfinite(dist)
    d = body.distance_query().signed_distance(vertices_m)
    others, k = others[hit], k[hit]
    above = d[others] > d[lifted[k]]
    out[others[above]] += delta[k[above]]
    return out


def _what_crosses(body, vertices_m: np.ndarray, faces: np.ndarray) -> str:
    """What the last lift still crosses: the body, or the garment's own layers (ipctk's test sees both, and a
    whole-garment lift can push an inner layer out through an outer one)."""
    from pipeline.geometry.intersections import self_intersection_count

    through_body = len(faces_through_body(body, vertices_m, faces, edge_length_reach(vertices_m, faces)))
    own = self_intersection_count(vertices_m, faces)
    return f"{through_body} faces through the body, {own} own face pairs crossing"


def edge_length_reach(vertices_m: np.ndarray, faces: np.ndarray) -> float:
    """The longest edge: an edge can only pass through the body if one of its ends is within this of it."""
    e = vertices_m[faces] - vertices_m[np.roll(faces, -1, axis=1)]
    return float(np.linalg.norm(e, axis=2).max())


def collision_body(body, n_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """The body decimated to about ``n_faces`` triangles, wound outwards, as the drape collides with it."""
    from pipeline.body.pose import make_proxy

    proxy = make_proxy(body.vertices, body.faces, n_faces)
    from pipeline.geometry.normals import outward_faces

    vertices = proxy.apply(body.vertices[None])[0]
    return vertices, outward_faces(vertices, proxy.faces)


def pattern_stitches(pattern: Pattern, meshes: list[PanelMesh]) -> list[Stitch]:
    out = []
    for s in pattern.stitches:
        ia, ib = pattern.panel_index(s.a.panel), pattern.panel_index(s.b.panel)
        a = meshes[ia].ref_vertices(s.a)
        b = meshes[ib].ref_vertices(s.b)
        out.append(Stitch(ia, a, ib, b[::-1] if s.reverse else b))
    return out


STITCH_CLOSED_M = 1.0e-3
"""Issue 16's check: every stitched pair of panel vertices ends within this of each other after settling."""


def settled_stitch_gap_m(pattern: Pattern, sewn: "SewnPattern") -> float:
    """The largest distance, in the settled garment, between the two panel vertices of any stitched pair (0 when
    each pair became one welded vertex, as sew_pattern makes them; a pair the weld missed shows here)."""
    offsets = np.cumsum([0] + [len(m.uv_m) for m in sewn.meshes])
    pairs = stitch_pairs(pattern_stitches(pattern, sewn.meshes), offsets)
    if not len(pairs):
        return 0.0
    ends = sewn.garment.vertices_m[sewn.garment.vertex_map[pairs]]
    return float(np.linalg.norm(ends[:, 0] - ends[:, 1], axis=1).max())


@dataclass(frozen=True)
class PatternSewConfig:
    relax_frames: int = 10
    """Weightless frames after the seams are closed: the cloth takes up the placement's distortion."""
    settle_frames: int = 24
    """Frames under gravity on the body."""
    body_faces: int = 6000
    """Triangles of the decimated body the cloth collides with (the drape's)."""
    retry_body_faces: int = 24000
    """... and, when the garment sewn against that cannot be lifted clear of the full body, the finer body it is sewn
    against once more: where the coarse one smooths over a crease (an armpit), cloth settles a centimetre inside the
    full body and no lift brings it out without crossing its own layers ("a blue shirt dress", seed 2)."""
    final_clearance_m: float = 0.004
    min_angle_deg: float = 20.0
    """Triangles the settle left thinner than this are smoothed out (connectivity kept)."""


def sew_pattern(
    pattern: Pattern,
    body,
    fabric: Fabric,
    vertex_budget: int,
    config: PatternSewConfig = PatternSewConfig(),
    progress=None,
) -> SewnPattern:
    """Mesh, place, close every seam at once, relax weightless, settle under gravity, and check the result.

    The panels are placed a few centimetres from where they sit, so each stitched pair is merged at its midpoint
    straight away (pulling pairs together frame by frame fights the cloth's own self-contact, which keeps two
    layers a contact thickness apart); the relaxation then spreads the seams' moves into the panels."""
    from pipeline.template.fitting import push_outside
    from pipeline.pattern.place import CLEARANCE_M

    report = progress or (lambda fraction, message: None)
    meshes, edge_len_m = mesh_pattern(pattern, vertex_budget)
    report(0.05, "placing the panels")
    placed = place_panels(pattern, meshes, body)
    panels = [Panel(p.name, m.uv_m, m.faces, x) for p, m, x in zip(pattern.panels, meshes, placed)]
    start, uv, faces, panel_id, offsets = _stack(panels)
    pairs = stitch_pairs(pattern_stitches(pattern, meshes), offsets)
    first_gap_m = float(np.linalg.norm(start[pairs[:, 0]] - start[pairs[:, 1]], axis=1).max()) if len(pairs) else 0.0
    welded = weld(start, faces, uv, panel_id, pairs)
    welded.vertices_m = push_outside(body, welded.vertices_m, CLEARANCE_M)
    report(0.1, "sewing")
    collider_m, collider_faces = collision_body(body, config.body_faces)
    stiffness = interfacing_scale(pattern)[welded.face_panel]
    creases = crease_scale(pattern, meshes, welded.vertex_map, welded.faces, welded.face_panel)
    relaxed = settle(welded, fabric, collider_m, collider_faces, SEW_SCHEDULE, config.relax_frames,
                     lambda f, m: report(0.1 + 0.3 * f, "sewing"), gravity=False, face_stretch_scale=stiffness,
                     face_bend_scale=creases)
    welded.vertices_m = relaxed
    settled = settle(welded, fabric, collider_m, collider_faces, SEW_SCHEDULE, config.settle_frames,
                     lambda f, m: report(0.4 + 0.5 * f, "settling"), face_stretch_scale=stiffness,
                     face_bend_scale=creases)
    # a hood is held off the head before the thin triangles that move leaves are relaxed
    # (pipeline.pattern.library.hoods)
    from pipeline.pattern.library.closures import raise_closures
    from pipeline.pattern.library.hoods import clear_head

    settled = clear_head(body, settled, pattern, meshes, welded.vertex_map)
    settled = relax_thin_triangles(settled, welded.faces, config.min_angle_deg)
    # the engine's contact is cloth vertex against body triangle, on a decimated body: lift what rests closer
    # than the final clearance to the full body, then judge against the full body
    clearance_m = final_clearance_m(edge_len_m, config.final_clearance_m)
    settled = lift_off_body(body, settled, welded.faces, clearance_m)
    settled = _relax_after_lift(body, settled, welded.faces, config.min_angle_deg, clearance_m)
    # buttons and zip teeth stand off the cloth last: the relax would flatten them and the lift would raise the
    # cloth round them to their height; moved away from the body, they cannot cross it
    # (pipeline.pattern.library.closures)
    settled = raise_closures(body, settled, welded.faces, pattern, meshes, welded.vertex_map)
    garment = SewnGarment(settled, welded.faces, welded.panel_id, welded.face_uv_m, first_gap_m, 0,
                          welded.vertex_map, welded.face_panel)
    openings = label_openings(pattern, meshes, garment)
    return SewnPattern(garment, meshes, placed, openings, edge_len_m)


RELAXED_CLEARANCE_M = 0.003
"""The least distance from the body a relaxed garment may keep without being lifted again (the smallest gap a
template keeps at rest)."""
RELIFT_ROUNDS = 4
RELIFT_MARGIN_DEG = 5.0
"""Relaxed to this much above the bound before each lift, which takes some of it back."""


def _relax_after_lift(body, vertices_m: np.ndarray, faces: np.ndarray, min_angle_deg: float,
                      clearance_m: float) -> np.ndarray:
    """The lift moves single vertices off the skin and can leave a triangle thinner than the bound; relax those
    once more, keeping the result only if it still clears the body. Where the relaxed triangles sink back into the
    body (cloth settled a centimetre inside the full body's armpit crease, which the decimated collider smooths
    over), relax and lift in turn until both hold; else the lifted garment is kept (and the angle check fails)."""
    from pipeline.pattern.relax import face_min_angles_deg
    from pipeline.template.fitting import push_outside

    if face_min_angles_deg(vertices_m, faces).min() >= min_angle_deg:
        return vertices_m
    relaxed = relax_thin_triangles(vertices_m, faces, min_angle_deg)
    # kept if it clears the body by the checks' bound too: relaxed in the tangent plane, a vertex in the armpit's
    # crease came back to 1.7 mm off the skin (hoodie seed 1 with a pouch)
    kept = body.distance_query().signed_distance(relaxed).min() >= RELAXED_CLEARANCE_M
    if kept and not cloth_crosses(relaxed, faces, body.vertices, body.faces):
        return relaxed
    current = vertices_m
    for _ in range(RELIFT_ROUNDS):
        current = push_outside(body, relax_thin_triangles(current, faces, min_angle_deg + RELIFT_MARGIN_DEG),
                               clearance_m, rounds=8)
        if (face_min_angles_deg(current, faces).min() >= min_angle_deg
                and not cloth_crosses(current, faces, body.vertices, body.faces)):
            return current
    return vertices_m


def label_openings(pattern: Pattern, meshes: list[PanelMesh], garment: SewnGarment) -> list[tuple[str, np.ndarray]]:
    """Each boundary loop of the welded garment, named by the opening label most of its vertices carry."""
    from pipeline.geometry.topology import boundary_loops

    offsets = np.cumsum([0] + [len(m.uv_m) for m in meshes])
    label_of: dict[int, str] = {}
    for name, edge, label in pattern.opening_edges():
        i = pattern.panel_index(name)
        for v in meshes[i].edge_vertices[edge]:
            label_of[int(garment.vertex_map[offsets[i] + v])] = label
    loops = []
    for loop in boundary_loops(garment.faces):
        votes = Counter(label_of.get(int(v), "") for v in loop)
        votes.pop("", None)
        # an open front runs from hem to neck and round: its loop is the front opening
        label = "front" if "front" in votes else votes.most_common(1)[0][0] if votes else "unknown"
        loops.append((label, np.asarray(loop)))
    return loops


def expected_openings(pattern: Pattern) -> list[str]:
    """The boundary loops a correctly sewn ``pattern`` has, by label (an open front's hem, neck (or hood) and
    front edges are one loop)."""
    labels = {label for _, _, label in pattern.opening_edges()}
    if "front" in labels:
        labels -= {"hem", "neck", "hood"}
    return sorted(labels)
