import torch

from pipeline.render.cameras import orbit_cameras
from pipeline.render.mesh_raster import rasterize
from pipeline.render.mesh_views import render_normals, render_positions, vertex_normals, view_dot_normal
from tests.render.scenes import icosphere


def test_vertex_normals_of_a_sphere_point_outwards():
    verts, faces = icosphere(2, 0.5)
    normals = vertex_normals(verts, faces)
    radial = verts / verts.norm(dim=-1, keepdim=True)
    assert ((normals * radial).sum(-1) > 0.99).all()
    batched = vertex_normals(torch.stack([verts, verts * 2]), faces)
    assert torch.allclose(batched[1], normals, atol=1e-6)


def test_rendered_positions_and_normals_of_a_sphere():
    verts, faces = icosphere(3, 0.5)
    cams = orbit_cameras([0.0, 40.0], [0.0, 200.0], 2.0, 45.0, 48)
    raster = rasterize(verts, faces, cameras=cams)
    covered = raster.face_id >= 0
    positions = render_positions(verts, faces, cams, raster=raster)
    radius = positions[covered].norm(dim=-1)
    assert (radius > 0.49).all() and (radius < 0.5 + 1e-4).all()
    normals = render_normals(verts, faces, cams, raster=raster)
    radial = positions[covered] / radius[:, None]
    assert ((normals[covered] * radial).sum(-1) > 0.995).all()
    assert (normals[~covered] == 0).all()


def test_view_dot_normal_is_negative_outside_and_positive_through_an_opening():
    """A closed sphere shows its outside; cutting away its front cap shows the inside (the hole mask)."""
    verts, faces = icosphere(3, 0.5)
    cams = orbit_cameras(0.0, 0.0, 2.0, 40.0, 40)
    closed = view_dot_normal(verts, faces, cams)
    covered = rasterize(verts, faces, cameras=cams).face_id >= 0
    assert (closed[covered] < 0).all()
    keep = verts[faces].mean(1)[:, 2] < 0.3  # drop the faces nearest the camera at +Z
    open_faces = faces[keep]
    opened = view_dot_normal(verts, open_faces, cams)
    assert (opened[0, 20, 20] > 0.5) and (opened > 0).sum() > 50
    assert (opened[~covered] == 0).all()


def test_view_dot_normal_has_gradients_for_the_hole_loss():
    verts, faces = icosphere(2, 0.5)
    v = verts.clone().requires_grad_(True)
    cams = orbit_cameras(20.0, 30.0, 2.0, 40.0, 24)
    view_dot_normal(v, faces, cams).sum().backward()
    assert v.grad is not None and v.grad.abs().sum() > 0


def test_vertex_normals_kernel_matches_the_torch_twin_with_gradients():
    from pipeline.render.mesh_views import vertex_normals_torch

    verts, faces = icosphere(2, 0.5, dtype=torch.float64)
    gen = torch.Generator().manual_seed(3)
    verts = verts + 0.05 * torch.randn(verts.shape, generator=gen, dtype=torch.float64)
    faces = faces[:-7]  # some vertices lose faces, an open boundary appears
    for batch in (verts, torch.stack([verts, 1.5 * verts.flip(-1)])):
        fast, slow = batch.clone().requires_grad_(True), batch.clone().requires_grad_(True)
        a, b = vertex_normals(fast, faces), vertex_normals_torch(slow, faces)
        assert torch.allclose(a, b, atol=1e-12)
        weights = torch.randn(a.shape, generator=gen, dtype=torch.float64)
        (a * weights).sum().backward()
        (b * weights).sum().backward()
        assert slow.grad.abs().max() > 0.1
        assert torch.allclose(fast.grad, slow.grad, rtol=1e-9, atol=1e-10)
