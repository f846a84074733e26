import numpy as np
import pytest
import torch

from pipeline.errors import InvalidInput
from pipeline.render.cameras import orbit_cameras, random_views
from pipeline.render.mesh_raster import interpolate, rasterize
from pipeline.render.mesh_reference import zbuffer_faces_reference
from tests.render.scenes import front_camera, icosphere, quad


def test_quad_facing_camera_has_its_distance_as_depth():
    cams = front_camera(32)
    verts, faces = quad(0.3, 0.2)
    raster = rasterize(verts, faces, cameras=cams)
    covered = raster.face_id >= 0
    # The square spans +-0.2 m at 1.7 m: its image side in pixels is 2 * f * 0.2 / 1.7.
    focal = cams.fy.item()
    side_px = 2 * focal * 0.2 / 1.7
    assert abs(covered.sum().item() - side_px**2) < 4 * side_px
    assert torch.allclose(raster.depth[covered], torch.full_like(raster.depth[covered], 1.7), atol=1e-6)
    assert (raster.depth[~covered] == 0).all()
    assert set(raster.face_id.unique().tolist()) == {-1, 0, 1}


def test_interpolated_positions_lie_on_the_pixel_rays_of_a_tilted_plane():
    """Perspective-correct barycentrics: interpolated world points equal ray-plane intersections."""
    cams = orbit_cameras(10.0, 30.0, 1.5, 60.0, 40)
    verts = torch.tensor([[-0.6, -0.5, -0.4], [0.7, -0.4, 0.3], [0.1, 0.6, -0.2]], dtype=torch.float64)
    faces = torch.tensor([[0, 1, 2]])
    raster = rasterize(verts, faces, cameras=cams)
    points = interpolate(verts, raster)[0]
    rows, cols = torch.nonzero(raster.face_id[0] >= 0, as_tuple=True)
    assert len(rows) > 200
    normal = torch.linalg.cross(verts[1] - verts[0], verts[2] - verts[0])
    center = cams.centers[0].double()
    rot = cams.rotations[0].double()
    ray_cam = torch.stack([(cols + 0.5 - cams.cx[0]) / cams.fx[0], (rows + 0.5 - cams.cy[0]) / cams.fy[0],
                           torch.ones(len(rows))], dim=-1).double()
    ray_world = ray_cam @ rot  # rows of R are camera axes in world
    t = ((verts[0] - center) @ normal) / (ray_world @ normal)
    expected = center + t[:, None] * ray_world
    assert torch.allclose(points[rows, cols], expected, atol=1e-4)
    depth_expected = t * 1.0  # ray_cam has unit z, so t is the camera depth
    assert torch.allclose(raster.depth[0, rows, cols], depth_expected, atol=1e-4)


def test_nearer_surface_wins_whatever_the_triangle_order():
    cams = front_camera(24)
    near_v, near_f = quad(0.2, 0.1)
    far_v, far_f = quad(-0.2, 0.3)
    for order in (0, 1):
        first, second = (near_v, far_v) if order == 0 else (far_v, near_v)
        verts = torch.cat([first, second])
        faces = torch.cat([near_f, near_f + 4])
        raster = rasterize(verts, faces, cameras=cams)
        center_face = raster.face_id[0, 12, 12].item()
        near_faces = {0, 1} if order == 0 else {2, 3}
        assert center_face in near_faces
        assert raster.depth[0, 12, 12].item() == pytest.approx(1.8, abs=1e-6)


def test_zbuffer_matches_dense_torch_reference_on_random_views():
    verts, faces = icosphere(1, 0.5)
    verts = verts * torch.tensor([1.0, 1.3, 0.7])
    cams = random_views(np.random.default_rng(3), 3, (20, 28), distance_m=(1.2, 2.0))
    raster = rasterize(verts, faces, cameras=cams)
    expected = zbuffer_faces_reference(cams.to_clip(verts), faces, 20, 28)
    agree = (raster.face_id == expected).float().mean().item()
    assert agree > 0.995
    assert ((raster.face_id >= 0) == (expected >= 0)).float().mean().item() > 0.998


def test_triangle_behind_the_camera_is_not_drawn():
    cams = front_camera(16)
    verts, faces = quad(2.5, 0.3)  # beyond the camera at z = 2
    raster = rasterize(verts, faces, cameras=cams)
    assert (raster.face_id == -1).all()


def _finite_difference(fn, x: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    grad = torch.zeros_like(x)
    flat = x.view(-1)
    for i in range(flat.numel()):
        old = flat[i].item()
        flat[i] = old + eps
        plus = fn(x).item()
        flat[i] = old - eps
        minus = fn(x).item()
        flat[i] = old
        grad.view(-1)[i] = (plus - minus) / (2 * eps)
    return grad


def test_interpolate_gradients_match_finite_differences():
    torch.manual_seed(0)
    cams = orbit_cameras([0.0, 25.0], [10.0, -40.0], 1.6, 50.0, 12)
    verts = torch.tensor([[-0.5, -0.4, 0.1], [0.5, -0.3, -0.1], [0.0, 0.5, 0.2], [0.4, 0.4, -0.3]],
                         dtype=torch.float64)
    faces = torch.tensor([[0, 1, 2], [1, 3, 2]])
    attr = torch.randn(4, 3, dtype=torch.float64)
    weights = torch.randn(2, 12, 12, 3, dtype=torch.float64)
    base_ids = rasterize(verts, faces, cameras=cams).face_id

    def loss(v: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        raster = rasterize(v, faces, cameras=cams)
        assert torch.equal(raster.face_id, base_ids)  # FD steps must not change coverage
        return (interpolate(a, raster) * weights).sum() + (raster.depth * weights[..., 0]).sum()

    v = verts.clone().requires_grad_(True)
    a = attr.clone().requires_grad_(True)
    loss(v, a).backward()
    fd_verts = _finite_difference(lambda x: loss(x, attr), verts.clone())
    fd_attr = _finite_difference(lambda x: loss(verts, x), attr.clone())
    assert torch.allclose(v.grad, fd_verts, rtol=1e-4, atol=1e-6)
    assert torch.allclose(a.grad, fd_attr, rtol=1e-6, atol=1e-8)
    assert v.grad.abs().max() > 0.1


def test_batched_attributes_and_clip_input():
    cams = orbit_cameras(0.0, [0.0, 90.0], 2.0, 40.0, 16)
    verts, faces = icosphere(1, 0.4, dtype=torch.float64)
    clip = cams.to_clip(verts)
    raster = rasterize(clip, faces, 16, 16)
    per_view = torch.stack([verts[:, :1], verts[:, 1:2] * 2])
    out = interpolate(per_view, raster)
    assert out.shape == (2, 16, 16, 1)
    assert (raster.face_id >= 0).sum() > 100
    assert torch.allclose(out[0], interpolate(verts[:, :1], raster)[0])
    assert torch.allclose(out[1], interpolate(verts[:, 1:2] * 2, raster)[1])
    assert not torch.allclose(out[1], interpolate(verts[:, :1], raster)[1])


def test_bad_inputs_name_the_field():
    cams = front_camera(8)
    verts, faces = quad(0.0, 0.2)
    with pytest.raises(InvalidInput) as err:
        rasterize(verts, faces + 10, cameras=cams)
    assert err.value.field == "faces"
    with pytest.raises(InvalidInput) as err:
        rasterize(verts[:, :2], faces, cameras=cams)
    assert err.value.field == "verts"
    raster = rasterize(verts, faces, cameras=cams)
    with pytest.raises(InvalidInput) as err:
        interpolate(torch.zeros(3, 2), raster)
    assert err.value.field == "attr"
    with pytest.raises(InvalidInput) as err:
        rasterize(verts, faces, cameras=cams, backend="metal")
    assert err.value.field == "backend"


def test_barycentric_kernel_matches_the_torch_twin_with_gradients():
    from pipeline.render.mesh_raster import perspective_barycentrics, perspective_barycentrics_torch

    verts, faces = icosphere(2, 0.5, dtype=torch.float64)
    cams = orbit_cameras([10.0, -30.0], [20.0, 150.0], 1.8, 50.0, (22, 30))
    raster = rasterize(verts, faces, cameras=cams)
    clip = cams.to_clip(verts).detach()
    fast, slow = clip.clone().requires_grad_(True), clip.clone().requires_grad_(True)
    args = (faces, raster.fg_index, raster.fg_face, 22, 30)
    a, b = perspective_barycentrics(fast, *args), perspective_barycentrics_torch(slow, *args)
    assert len(a) > 250
    assert torch.allclose(a, b, atol=1e-12)
    weights = torch.randn(a.shape, generator=torch.Generator().manual_seed(2), dtype=torch.float64)
    (a * weights).sum().backward()
    (b * weights).sum().backward()
    assert slow.grad.abs().max() > 0.1
    assert torch.allclose(fast.grad, slow.grad, rtol=1e-9, atol=1e-10)


def test_interpolate_kernel_matches_the_torch_twin_with_gradients():
    from pipeline.render.mesh_raster import interpolate_torch

    verts, faces = icosphere(2, 0.5, dtype=torch.float64)
    cams = orbit_cameras([10.0, -30.0], [20.0, 150.0], 1.8, 50.0, (22, 30))
    gen = torch.Generator().manual_seed(8)
    for shape in ((len(verts), 5), (len(cams), len(verts), 2)):
        attr = torch.randn(shape, generator=gen, dtype=torch.float64)
        results = []
        for fn in (interpolate, interpolate_torch):
            v, a = verts.clone().requires_grad_(True), attr.clone().requires_grad_(True)
            image = fn(a, rasterize(v, faces, cameras=cams))
            weights = torch.randn(image.shape, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
            (image * weights).sum().backward()
            results.append((image, v.grad, a.grad))
        (fast, fast_v, fast_a), (slow, slow_v, slow_a) = results
        assert torch.allclose(fast, slow, atol=1e-12)
        assert slow_v.abs().max() > 0.1 and slow_a.abs().max() > 0.1
        assert torch.allclose(fast_v, slow_v, rtol=1e-9, atol=1e-10)
        assert torch.allclose(fast_a, slow_a, rtol=1e-9, atol=1e-10)
