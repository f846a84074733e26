import numpy as np
import pytest
import torch

from pipeline.deform.guidance import read_views, resize_guidance
from pipeline.errors import InvalidInput
from pipeline.render.cameras import paper_views
from pipeline.splats.views import write_views_npz


def _views(size: int = 16):
    cams = paper_views(2.0, 30.0, size)
    gen = torch.Generator().manual_seed(0)
    rgb = torch.rand(len(cams), size, size, 3, generator=gen)
    alpha = torch.zeros(len(cams), size, size)
    alpha[:, 4:12, 4:12] = 0.9
    normals = torch.nn.functional.normalize(torch.randn(len(cams), size, size, 3, generator=gen), dim=-1)
    return cams, rgb, alpha, normals * (alpha[..., None] > 0)


def test_reads_the_splats_stage_views_file(tmp_path):
    cams, rgb, alpha, normals = _views()
    write_views_npz(tmp_path / "views.npz", cams, rgb, alpha, 0.8, normals)
    guidance = read_views(tmp_path / "views.npz")
    assert len(guidance) == 24
    torch.testing.assert_close(guidance.cameras.world_to_cam, cams.world_to_cam)
    torch.testing.assert_close(guidance.cameras.fx, cams.fx)
    assert guidance.mask.dtype == torch.float32 and set(guidance.mask.unique().tolist()) == {0.0, 1.0}
    assert float(guidance.mask.sum()) == 24 * 64
    assert float((guidance.rgb - rgb).abs().max()) <= 0.5 / 255 + 1e-6
    assert float((guidance.normals - normals).abs().max()) < 1e-3


def test_resizing_keeps_the_projection_of_a_point(tmp_path):
    cams, rgb, alpha, normals = _views(32)
    write_views_npz(tmp_path / "views.npz", cams, rgb, alpha, 0.8, normals)
    small = resize_guidance(read_views(tmp_path / "views.npz"), 16)
    point = torch.tensor([[0.1, 0.2, -0.05]])
    big_uv, _ = cams.project(point)
    small_uv, _ = small.cameras.project(point)
    torch.testing.assert_close(small_uv, big_uv * 0.5)
    assert small.mask.shape == (24, 16, 16) and float(small.mask.sum()) == pytest.approx(24 * 16, abs=1e-3)


def test_a_views_file_without_normals_is_refused_naming_the_file(tmp_path):
    np.savez(tmp_path / "views.npz", world_to_cam=np.zeros((1, 4, 4)), intrinsics=np.zeros((1, 3, 3)),
             rgb=np.zeros((1, 4, 4, 3), np.uint8), mask=np.zeros((1, 4, 4), bool))
    with pytest.raises(InvalidInput) as err:
        read_views(tmp_path / "views.npz")
    assert err.value.field == "views.npz" and "normals" in err.value.message


def test_pixel_rays_point_from_the_camera_through_a_projected_point():
    from pipeline.deform.render_ops import pixel_rays

    cams = paper_views(2.0, 30.0, 32)
    point = torch.tensor([[0.13, -0.21, 0.07]])
    uv, _ = cams.project(point)
    rays = pixel_rays(cams)
    for view in (0, 9, 20):
        col, row = int(uv[view, 0, 0]), int(uv[view, 0, 1])
        towards = torch.nn.functional.normalize(point[0] - cams.centers[view], dim=0)
        # The pixel's centre ray is within half a pixel of the point's ray.
        assert float(torch.dot(rays[view, row, col], towards)) > np.cos(np.radians(30.0 / 32))
