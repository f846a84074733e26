"""The machinery under the lapels, without a sew: a pressed crease's bending multiple reaches the engine's bending
edges in the engine's own order; only a turned-back panel's triangles along its seam are creased; the lapels and
the collar start turned back (each lapel over its front, on its side of the roll line, the collar's seam on the
neckline); and a local lift off the body carries the cloth lying on the lifted cloth with it."""

from __future__ import annotations

import numpy as np

from pipeline.cloth.piece import ClothPiece
from pipeline.cloth.simulate import edge_bend_scale
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.cut import cut_pattern
from pipeline.pattern.design import design_from_spec
from pipeline.pattern.mesh import mesh_pattern
from pipeline.pattern.place import place_panels
from pipeline.pattern.sewing import CREASE_BEND_SCALE, carry_outer_layers, crease_scale, pattern_stitches
from pipeline.pattern.turn import TURN_LIFT_M


def test_a_crease_s_multiple_reaches_the_engine_s_edges_in_its_order():
    from newton.utils import MeshAdjacency

    faces = np.array([[0, 1, 2], [2, 1, 3]])
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    piece = ClothPiece(np.c_[uv, np.zeros(4)], faces, uv[faces].reshape(-1, 2), np.arange(6).reshape(-1, 3),
                       bend_scale=np.array([1.0, 0.02]))
    scale = edge_bend_scale(piece)
    tris = MeshAdjacency(faces).edge_tri_indices
    assert len(scale) == len(tris) == 5
    for (f0, f1), k in zip(tris, scale):
        # the shared edge and the creased triangle's own edges take the crease's multiple, the others 1
        assert k == (0.02 if 1 in (f0, f1) else 1.0), (f0, f1, k)


def _cut(prompt: str, body):
    spec = parse_prompt(prompt)
    design = design_from_spec(spec, 0)
    return cut_pattern(design, spec, body, 0)


def test_only_the_turned_back_panels_triangles_along_their_seams_are_creased(body):
    pattern = _cut("a black blazer", body)
    meshes, vertex_map, faces, face_panel = _welded_parts(pattern, body)
    scale = crease_scale(pattern, meshes, vertex_map, faces, face_panel)
    names = np.array([p.name for p in pattern.panels])[face_panel]
    creased = scale == CREASE_BEND_SCALE
    assert set(np.unique(names[creased])) == {"lapel_l", "lapel_r", "collar"}
    assert np.all(scale[~creased] == 1.0)
    for name in ("lapel_l", "lapel_r", "collar"):
        # a row of triangles along the seam, not the whole panel
        assert 0 < creased[names == name].sum() < 0.8 * (names == name).sum(), name
    plain = _cut("a beige knit cardigan", body)
    assert crease_scale(plain, *_welded_parts(plain, body)) is None


def _welded_parts(pattern, body):
    from pipeline.cloth.sew import Panel, _stack, stitch_pairs, weld

    meshes, _ = mesh_pattern(pattern, 3000)
    placed = place_panels(pattern, meshes, body)
    start, uv, faces, panel_id, offsets = _stack([Panel(p.name, m.uv_m, m.faces, x)
                                                  for p, m, x in zip(pattern.panels, meshes, placed)])
    welded = weld(start, faces, uv, panel_id, stitch_pairs(pattern_stitches(pattern, meshes), offsets))
    return meshes, welded.vertex_map, welded.faces, welded.face_panel


def test_the_lapels_and_the_collar_start_turned_back(body):
    """Placed (before sewing), each lapel lies over its front: its points on the front's side of the roll line
    (further from the centre than the seam's), over the chest, up to ``TURN_LIFT_M`` plus a few mm further from the
    body than the front under it; the collar's seam starts on the neckline and its outer edge below it at the back."""
    pattern = _cut("a navy double-breasted wool coat", body)
    meshes, _ = mesh_pattern(pattern, 3000)
    placed = place_panels(pattern, meshes, body)
    d = body.distance_query()
    for lapel, side in (("lapel_l", 1.0), ("lapel_r", -1.0)):
        i = pattern.panel_index(lapel)
        seam = meshes[i].edge_vertices[[e.label for e in pattern.panels[i].edges].index("join")]
        x = placed[i]
        assert side * x[:, 0].mean() > side * x[seam, 0].mean() + 0.02, lapel
        assert x[:, 2].min() > 0.0, f"{lapel} lies on the front of the body"
        host = placed[pattern.panel_index(lapel.replace("lapel", "front"))]
        gap = np.median(d.signed_distance(x)) - np.median(d.signed_distance(host[np.linalg.norm(
            host - x.mean(axis=0), axis=1) < 0.05]))
        assert 0.0 < gap < TURN_LIFT_M + 0.01, (lapel, gap)
    i = pattern.panel_index("collar")
    labels = [e.label for e in pattern.panels[i].edges]
    seam = np.concatenate([meshes[i].edge_vertices[k] for k, e in enumerate(labels) if e.startswith("join")])
    outer = np.concatenate([meshes[i].edge_vertices[k] for k, e in enumerate(labels) if e == "neck"])
    x = placed[i]
    behind = lambda ids: ids[x[ids, 2] < body.landmarks["neck_base"][2] - 0.02]
    assert x[behind(outer), 1].mean() < x[behind(seam), 1].mean() - 0.02


def test_a_local_lift_carries_the_layer_lying_on_the_lifted_cloth(body):
    """Two layers over the chest, 3 and 8 mm off the body, the outer one straight over the inner: lifting the inner
    to 12 mm moves the outer one out by the same amount (left alone, the inner would end outside it); cloth farther
    than ``LAYER_REACH_M`` stays where it is."""
    chest = body.landmarks["chest"] + np.array([0.05, 0.0, 0.0])
    query = body.distance_query()
    normal = np.array([0.0, 0.0, 1.0])
    surface = chest + normal * (0.2 - query.signed_distance((chest + 0.2 * normal)[None])[0])
    inner, outer, far = surface + 0.003 * normal, surface + 0.008 * normal, surface + np.array([0.1, 0.0, 0.008])
    vertices = np.stack([inner, outer, far])
    lifted_to = (surface + 0.012 * normal)[None]
    out = carry_outer_layers(body, vertices, np.array([0]), lifted_to)
    assert np.allclose(out[0], lifted_to[0])
    assert np.allclose(out[1], outer + (lifted_to[0] - inner)), "the layer on top moved out with it"
    assert np.allclose(out[2], far)
    d = query.signed_distance(out)
    assert d[1] > d[0] + 0.004
