"""Tangent-space normal maps: the frame, the bake of a known bumped surface, its seams, and normals from views."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from texture_scenes import open_tube, ring_cameras
from pipeline.export.gltf import vertex_normals
from pipeline.render.mesh_raster import rasterize
from pipeline.texture.bake import texel_raster
from pipeline.texture.normal_map import (FLAT_RGB, MIN_TANGENT_Z, ViewNormals, bake_normal_map, decode_normal_map,
                                         held_out_normal_error_deg, vertex_tangents,
                                         world_to_tangent, tangent_to_world)
from pipeline.texture.seams import edge_sides
from pipeline.texture.uv import unwrap

SIZE = 256
BUMP_PERIOD_M = 0.1


def bumped_normals(points_m: np.ndarray) -> np.ndarray:
    """A known bumped surface's normals on the tube: the radial direction tilted up and down by horizontal
    ridges (up to ~27 deg) and sideways by a slow twist round the tube."""
    p = np.asarray(points_m, dtype=np.float64)
    radial = np.column_stack([p[:, 0], np.zeros(len(p)), p[:, 2]])
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    around = np.column_stack([radial[:, 2], np.zeros(len(p)), -radial[:, 0]])
    angle = np.arctan2(p[:, 0], p[:, 2])
    n = radial + 0.5 * np.sin(2 * np.pi * p[:, 1] / BUMP_PERIOD_M)[:, None] * np.array([0.0, 1.0, 0.0]) \
        + 0.2 * np.cos(3 * angle)[:, None] * around
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip((a * b).sum(1), -1.0, 1.0)))


@pytest.fixture(scope="module")
def tube():
    vertices, faces, _ = open_tube()
    mesh = unwrap(vertices, faces, SIZE, 4)
    normals = vertex_normals(mesh.vertices_m, mesh.faces)
    return mesh, normals, vertex_tangents(mesh.vertices_m, mesh.faces, mesh.uvs, normals)


def _surface_samples(mesh, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    face = rng.integers(0, len(mesh.faces), count)
    bary = rng.dirichlet(np.ones(3), count)
    points = (bary[..., None] * mesh.vertices_m[mesh.faces[face]]).sum(1)
    return face, bary, points


def test_tangents_follow_u_and_their_sign_follows_v():
    # A flat grid in z = 0, normal +z: u along +x and v along +y give T = +x, w = +1; mirrored u gives w = -1.
    xs, ys = np.meshgrid(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    vertices = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(25)])
    quads = [[r * 5 + c, r * 5 + c + 1, (r + 1) * 5 + c + 1, (r + 1) * 5 + c] for r in range(4) for c in range(4)]
    faces = np.array([[a, b, c] for a, b, c, d in quads] + [[a, c, d] for a, b, c, d in quads])
    normals = np.tile([0.0, 0.0, 1.0], (25, 1))
    plain = vertex_tangents(vertices, faces, vertices[:, :2], normals)
    np.testing.assert_allclose(plain, np.tile([1.0, 0.0, 0.0, 1.0], (25, 1)), atol=1e-6)
    mirrored = vertex_tangents(vertices, faces, np.column_stack([1 - vertices[:, 0], vertices[:, 1]]), normals)
    np.testing.assert_allclose(mirrored, np.tile([-1.0, 0.0, 0.0, -1.0], (25, 1)), atol=1e-6)


def test_tangents_are_unit_orthogonal_and_signed_on_the_tube(tube):
    mesh, normals, tangents = tube
    assert tangents.shape == (len(mesh.vertices_m), 4) and tangents.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(tangents[:, :3], axis=1), 1.0, atol=1e-5)
    assert np.abs((tangents[:, :3] * normals).sum(1)).max() < 1e-5
    assert set(np.unique(tangents[:, 3])) <= {-1.0, 1.0}


def test_tangent_space_round_trip_is_exact():
    rng = np.random.default_rng(1)
    frames = np.eye(3)[None] + 0.2 * rng.normal(size=(500, 3, 3))  # not orthonormal, as interpolated frames
    frames /= np.linalg.norm(frames, axis=1, keepdims=True)
    world = frames[..., 2] + 0.4 * rng.normal(size=(500, 3))
    world /= np.linalg.norm(world, axis=1, keepdims=True)
    # Normals well above the surface go there and back exactly; those under its horizon are tilted up.
    raw = np.linalg.solve(frames, world[..., None])[..., 0]
    keep = raw[:, 2] / np.linalg.norm(raw, axis=1) > 0.1
    assert 100 < keep.sum() < 500
    local = world_to_tangent(frames[keep], world[keep])
    np.testing.assert_allclose(tangent_to_world(frames[keep], local), world[keep], atol=1e-9)
    tilted = world_to_tangent(frames[~keep], world[~keep])
    assert np.all(tilted[:, 2] >= MIN_TANGENT_Z - 1e-12)


def test_a_known_bumped_surface_bakes_to_normals_that_decode_back(tube):
    mesh, normals, tangents = tube
    image, filled = bake_normal_map(lambda p, n: bumped_normals(p), mesh, normals, tangents, SIZE, 16)
    assert image.shape == (SIZE, SIZE, 3) and 0.3 < filled.mean() < 1.0
    face, bary, points = _surface_samples(mesh, 5000)
    # What a viewer shades with, from the 8-bit PNG, at points that are not texel centres.
    png = np.round(image * 255) / 255
    error = _angles_deg(decode_normal_map(png, mesh, normals, tangents, face, bary), bumped_normals(points))
    assert np.median(error) < 0.5 and np.percentile(error, 99) < 1.5, (np.median(error), np.percentile(error, 99))
    # The map does real work: the mesh's own normals are far from the bumped ones.
    mesh_only = vertex_normals(mesh.vertices_m, mesh.faces)
    plain = (bary[..., None] * mesh_only[mesh.faces[face]]).sum(1)
    plain /= np.linalg.norm(plain, axis=1, keepdims=True)
    assert np.median(_angles_deg(plain, bumped_normals(points))) > 8.0


def _jumps_across_edges_deg(image, mesh, normals, tangents, step: float = 0.02) -> dict[str, float]:
    """Mean angle between the decoded normals just inside the two triangles of each edge, over seam edges and
    over edges inside charts (a tangent-space map differs across a seam; what a viewer shades with must not)."""
    faces, slots, same = edge_sides(mesh)
    out = {}
    for name, chosen in (("seam", ~same), ("interior", same)):
        index = np.nonzero(chosen)[0]
        decoded = []
        for side in (0, 1):
            face, slot = faces[index, side], slots[index, side]
            welded = mesh.source_vertex[mesh.faces[face[:, None], slot]]  # [E, 2]
            flip = welded[:, 0] != mesh.source_vertex[mesh.faces[faces[index, 0][:, None], slots[index, 0]]][:, 0]
            bary = np.zeros((len(index), 3))
            first, second = np.where(flip, slot[:, 1], slot[:, 0]), np.where(flip, slot[:, 0], slot[:, 1])
            rows = np.arange(len(index))
            bary[rows, first], bary[rows, second] = 0.3, 0.7  # the same point of the edge from both sides
            bary = (1 - step) * bary + step / 3.0  # a step into this side's triangle
            decoded.append(decode_normal_map(image, mesh, normals, tangents, face, bary))
        out[name] = float(_angles_deg(decoded[0], decoded[1]).mean())
    return out


def test_normal_map_gutters_are_dilated_so_seams_do_not_show(tube):
    mesh, normals, tangents = tube
    dilated, filled = bake_normal_map(lambda p, n: bumped_normals(p), mesh, normals, tangents, SIZE, 16)
    bare, _ = bake_normal_map(lambda p, n: bumped_normals(p), mesh, normals, tangents, SIZE, 0)
    assert np.allclose(bare[~filled], FLAT_RGB)
    good = _jumps_across_edges_deg(dilated, mesh, normals, tangents)
    bad = _jumps_across_edges_deg(bare, mesh, normals, tangents)
    # Gutter texels copy their nearest chart texel, so a lookup at a chart's edge is close but not exact.
    assert good["seam"] < 1.5 and good["seam"] < 3.0 * good["interior"], good
    assert bad["seam"] > 3.0 * good["seam"], (bad, good)


def _normal_views(mesh_vertices, faces, cameras):
    """World normal maps of the bumped tube, turned to face each camera, with the coverage mask."""
    verts = torch.as_tensor(mesh_vertices, dtype=torch.float32)
    raster = rasterize(verts, torch.as_tensor(faces), cameras=cameras)
    points = (raster.fg_bary[..., None].double() * verts[raster.faces[raster.fg_face]].double()).sum(1).numpy()
    n = bumped_normals(points)
    to_cam = cameras.centers.double().numpy()[raster.fg_view.numpy()] - points
    n = np.where(((n * to_cam).sum(1) < 0)[:, None], -n, n)
    b, h, w = raster.shape
    image = torch.zeros(b * h * w, 3)
    image[raster.fg_index] = torch.as_tensor(n, dtype=torch.float32)
    return image.reshape(b, h, w, 3), raster.coverage


def test_view_normals_recover_the_bumps_and_respect_occlusion():
    vertices, faces, _ = open_tube()
    cameras = ring_cameras(24, 192)
    normal_maps, mask = _normal_views(vertices, faces, cameras)
    verts, faces_t = torch.as_tensor(vertices, dtype=torch.float32), torch.as_tensor(faces)
    mesh = unwrap(vertices, faces, SIZE, 4)
    points, _, face, bary = texel_raster(mesh, 128)
    mesh_n = vertex_normals(mesh.vertices_m, mesh.faces)
    n_at = (bary[..., None] * mesh_n[mesh.faces[face]]).sum(1)
    n_at /= np.linalg.norm(n_at, axis=1, keepdims=True)
    source = ViewNormals(verts, faces_t, cameras, normal_maps, mask)
    got = source(points, n_at)
    assert source.seen_share > 0.9
    error = _angles_deg(got, bumped_normals(points))
    assert np.median(error) < 1.0 and np.percentile(error, 90) < 2.0, (np.median(error), np.percentile(error, 90))
    # Without the depth test the far side of the tube borrows the near side's normals through it.
    blind = ViewNormals(verts, faces_t, cameras, normal_maps, mask, depth_tol_m=10.0)
    assert np.median(_angles_deg(blind(points, n_at), bumped_normals(points))) > 5 * np.median(error)


def test_held_out_score_sees_what_the_map_adds(tube):
    mesh, normals, tangents = tube
    vertices, faces, _ = open_tube()
    image, _ = bake_normal_map(lambda p, n: bumped_normals(p), mesh, normals, tangents, SIZE, 16)
    cameras = ring_cameras(3, 128, azimuth_offset_deg=20.0, elevations=(10.0,))
    reference, mask = _normal_views(vertices, faces, cameras)
    mapped, plain = held_out_normal_error_deg(np.round(image * 255) / 255, mesh, normals, tangents, cameras,
                                              reference, mask)
    assert mapped < 1.0 and plain > 8.0, (mapped, plain)
    flat = np.full(image.shape, FLAT_RGB)
    flat_mapped, _ = held_out_normal_error_deg(flat, mesh, normals, tangents, cameras, reference, mask)
    assert abs(flat_mapped - plain) < 0.5  # a flat map shades as the mesh does
