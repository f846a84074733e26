"""UV unwrap, bake at texel centres, gutter dilation and the seam metric, on the tube with known colours."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from texture_scenes import open_tube, stripe_colour
from pipeline.errors import InvalidInput
from pipeline.texture.bake import bake_texture, dilate_gutters, sample_texture
from pipeline.texture.seams import seam_report
from pipeline.texture.uv import split_openings, unwrap

SIZE = 256


@pytest.fixture(scope="module")
def tube():
    vertices, faces, rims = open_tube()
    return vertices, faces, rims, unwrap(vertices, faces, SIZE, 4)


def _field(points):
    return stripe_colour(points).numpy()


def test_unwrap_splits_only_along_seams(tube):
    vertices, faces, rims, mesh = tube
    assert mesh.charts >= 1 and 0.3 < mesh.utilization <= 1.0
    np.testing.assert_allclose(mesh.vertices_m, vertices[mesh.source_vertex])
    np.testing.assert_array_equal(mesh.source_vertex[mesh.faces], faces)  # same triangles, same order
    assert mesh.uvs.min() >= 0.0 and mesh.uvs.max() <= 1.0
    loops = split_openings(rims, mesh.source_vertex)
    for label, loop in loops.items():
        np.testing.assert_array_equal(mesh.source_vertex[loop], rims[label])


def test_baked_texture_reproduces_the_field_at_surface_points(tube):
    _, _, _, mesh = tube
    texture, filled = bake_texture(_field, mesh, SIZE, 16)
    rng = np.random.default_rng(0)
    face = rng.integers(0, len(mesh.faces), 4000)
    bary = rng.dirichlet(np.ones(3), 4000)
    corners = mesh.faces[face]
    points = (bary[..., None] * mesh.vertices_m[corners]).sum(1)
    uvs = (bary[..., None] * mesh.uvs[corners]).sum(1)
    looked_up = sample_texture(torch.as_tensor(texture), torch.as_tensor(uvs, dtype=torch.float32)).numpy()
    error = np.abs(looked_up - _field(points))
    assert np.median(error) < 0.01 and np.percentile(error, 99) < 0.08


def test_dilation_fills_exactly_the_gutter():
    image = np.zeros((40, 40, 3), np.float32)
    filled = np.zeros((40, 40), bool)
    filled[10:14, 10:14] = True
    image[filled] = (1.0, 0.5, 0.25)
    out = dilate_gutters(image, filled, 5)
    np.testing.assert_allclose(out[5, 12], (1.0, 0.5, 0.25))  # 5 px above the chart
    np.testing.assert_allclose(out[4, 12], 0.0)  # 6 px: beyond the gutter
    np.testing.assert_allclose(out[16, 16], (1.0, 0.5, 0.25))  # diagonal, distance sqrt(8)


def test_seam_metric_sees_an_undilated_bake(tube):
    _, _, _, mesh = tube
    dilated, _ = bake_texture(_field, mesh, SIZE, 16)
    bare, _ = bake_texture(_field, mesh, SIZE, 0, background=(0.0, 0.0, 0.0))
    good, bad = seam_report(mesh, dilated), seam_report(mesh, bare)
    assert good.seam_edges > 0 and good.interior_edges > good.seam_edges
    assert good.ratio < 2.0
    assert bad.seam_jump > 3 * good.seam_jump
    assert abs(bad.interior_jump - good.interior_jump) < 0.5 * good.interior_jump  # inside charts: unchanged


def test_unwrap_refuses_a_bad_mesh():
    with pytest.raises(InvalidInput) as err:
        unwrap(np.zeros((3, 2)), np.array([[0, 1, 2]]), 256, 4)
    assert err.value.field == "mesh"
