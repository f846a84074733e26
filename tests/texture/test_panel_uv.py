"""Pattern UVs: a sewn garment's texture charts are its panels, at one texel density, grain along v."""

import numpy as np
import pytest

from pipeline.geometry.panel_chart import PanelChart
from pipeline.texture.bake import texel_raster
from pipeline.texture.panel_uv import panel_unwrap


def _folded_panels():
    """A 0.4 x 0.6 m front panel (z = 0) and a 0.3 x 0.6 m side panel (x = 0) sewn along x = z = 0; the side
    panel's pattern coordinates start at its own origin."""
    def grid(width, nx):
        xs, ys = np.linspace(0.0, width, nx), np.linspace(0.0, 0.6, 7)
        points = np.array([(x, y) for y in ys for x in xs])
        quads = [(j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i) for j in range(6) for i in range(nx - 1)]
        return points, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])

    front_uv, front_faces = grid(0.4, 5)
    side_uv, side_faces = grid(0.3, 4)
    vertices = np.vstack([np.c_[front_uv[:, 0], front_uv[:, 1], np.zeros(len(front_uv))],
                          np.c_[np.zeros(len(side_uv)), side_uv[:, 1], -side_uv[:, 0]]])
    # sewn: the side panel's seam column is the front's (one vertex each)
    index = np.arange(len(side_uv)) + len(front_uv)
    seam = side_uv[:, 0] == 0.0
    index[seam] = np.flatnonzero(front_uv[:, 0] == 0.0)
    faces = np.vstack([front_faces, index[side_faces]])
    face_uv = np.concatenate([front_uv[front_faces], side_uv[side_faces] + [2.0, 3.0]])
    face_panel = np.r_[np.zeros(len(front_faces), int), np.ones(len(side_faces), int)]
    return vertices, faces, face_uv, face_panel


def _garment_on(vertices, faces, rng):
    """The 'deformed' garment: the same surface re-triangulated finer (each triangle split in four) and moved a
    millimetre off it, as the deformer leaves a remeshed template."""
    mids = {}
    verts = list(vertices)

    def mid(a, b):
        key = (min(a, b), max(a, b))
        if key not in mids:
            mids[key] = len(verts)
            verts.append((vertices[a] + vertices[b]) / 2)
        return mids[key]

    out = []
    for a, b, c in faces:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        out += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    verts = np.array(verts)
    return verts + rng.normal(0, 1e-3, verts.shape), np.array(out)


def test_each_panel_is_one_chart_at_one_density_with_the_grain_along_v():
    vertices, faces, face_uv, face_panel = _folded_panels()
    chart = PanelChart(vertices, faces, face_uv)
    garment_v, garment_f = _garment_on(vertices, faces, np.random.default_rng(0))
    mesh = panel_unwrap(chart, face_panel, garment_v, garment_f, 256, 4)
    assert mesh.charts == 2
    assert mesh.uvs.min() >= 0.0 and mesh.uvs.max() <= 1.0
    # one density: every edge's UV length over its 3D length is the same on both charts
    tri, uv = mesh.vertices_m[mesh.faces], mesh.uvs[mesh.faces]
    ratio = (np.linalg.norm(uv - np.roll(uv, -1, 1), axis=2) / np.linalg.norm(tri - np.roll(tri, -1, 1), axis=2)).ravel()
    assert np.std(ratio) / np.mean(ratio) < 0.02, "one texel density (the 1 mm noise aside)"
    # grain along v: going up the garment (3D +Y) is going up the atlas (+v), on both panels
    e3 = (tri - np.roll(tri, -1, 1)).reshape(-1, 3)
    e2 = (uv - np.roll(uv, -1, 1)).reshape(-1, 2)
    vertical = np.abs(e3[:, 1]) > 0.99 * np.linalg.norm(e3, axis=1)
    assert vertical.sum() > 50
    assert np.all(np.sign(e2[vertical, 1]) == np.sign(e3[vertical, 1]))
    assert np.all(np.abs(e2[vertical, 0]) < 0.2 * np.abs(e2[vertical, 1]))
    # the seam is cut: the vertices on it have one copy per panel
    on_seam = np.abs(garment_v[:, 0]) + np.abs(garment_v[:, 2]) < 3e-3
    used = np.zeros(len(garment_v), bool)
    used[garment_f.ravel()] = True
    copies = np.bincount(mesh.source_vertex, minlength=len(garment_v))
    assert np.all(copies[used & ~on_seam] == 1) and np.all(copies[used & on_seam] == 2) and (used & on_seam).sum() >= 13


def test_the_charts_do_not_overlap_and_the_bake_covers_them():
    vertices, faces, face_uv, face_panel = _folded_panels()
    mesh = panel_unwrap(PanelChart(vertices, faces, face_uv), face_panel, vertices, faces, 128, 4)
    _, texels, face_under, _ = texel_raster(mesh, 128)
    assert len(np.unique(texels)) == len(texels), "no texel lies under two triangles"
    covered = len(texels) / 128**2
    assert covered == pytest.approx(mesh.utilization, abs=0.03) and covered > 0.3
    panel_of_face = face_panel[np.arange(len(faces))]  # the garment here is the template itself
    assert set(panel_of_face[face_under]) == {0, 1}
