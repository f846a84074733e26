import math

import numpy as np
import pytest
import torch

from pipeline.errors import InvalidInput
from pipeline.render.cameras import Cameras, eval_ring, orbit_cameras, paper_views, random_views


def test_point_in_front_projects_inside_image_with_its_depth():
    cams = orbit_cameras(0.0, 0.0, 2.0, 40.0, (48, 64))
    points = torch.tensor([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.5]])
    uv, depth = cams.project(points)
    assert torch.allclose(uv[0, 0], torch.tensor([32.0, 24.0]), atol=1e-4)
    assert torch.allclose(depth[0], torch.tensor([2.0, 2.0, 2.0, 1.5]), atol=1e-5)
    # World +X is image right, world up (+Y) is image up (smaller row).
    assert uv[0, 1, 0] > 32.0 and abs(uv[0, 1, 1] - 24.0) < 1e-4
    assert uv[0, 2, 1] < 24.0 and abs(uv[0, 2, 0] - 32.0) < 1e-4
    focal = 24.0 / math.tan(math.radians(20.0))
    assert uv[0, 1, 0].item() == pytest.approx(32.0 + focal * 0.1 / 2.0, abs=1e-3)


def test_point_behind_camera_has_negative_depth():
    cams = orbit_cameras(0.0, 90.0, 2.0, 40.0, 32)  # camera on +X
    _, depth = cams.project(torch.tensor([[4.0, 0.0, 0.0]]))
    assert depth.item() == pytest.approx(-2.0, abs=1e-5)


def test_clip_space_agrees_with_pixel_projection():
    cams = random_views(np.random.default_rng(0), 5, (40, 60))
    points = torch.randn(20, 3) * 0.3
    uv, depth = cams.project(points)
    clip = cams.to_clip(points)
    ndc = clip[..., :3] / clip[..., 3:]
    assert torch.allclose(clip[..., 3], depth, atol=1e-5)
    assert torch.allclose((ndc[..., 0] + 1) * 30.0, uv[..., 0], atol=1e-3)
    assert torch.allclose((ndc[..., 1] + 1) * 20.0, uv[..., 1], atol=1e-3)
    assert ((ndc[..., 2] > -1) & (ndc[..., 2] < 1)).all()


def test_paper_views_positions_and_orientation():
    cams = paper_views(3.0, 50.0, 64, target=(0.0, 1.0, 0.0))
    assert len(cams) == 24
    centers = cams.centers
    offsets = centers - torch.tensor([0.0, 1.0, 0.0])
    assert torch.allclose(offsets.norm(dim=-1), torch.full((24,), 3.0), atol=1e-5)
    elev = torch.rad2deg(torch.asin(offsets[:, 1] / 3.0))
    expected = torch.tensor([-36.0] * 8 + [0.0] * 8 + [36.0] * 8)
    assert torch.allclose(elev, expected, atol=1e-3)
    rot = cams.rotations
    assert torch.allclose(rot @ rot.transpose(1, 2), torch.eye(3).expand(24, 3, 3), atol=1e-5)
    # Every camera sees the target at the image centre.
    uv, depth = cams.project(torch.tensor([[0.0, 1.0, 0.0]]))
    assert torch.allclose(uv, torch.full_like(uv, 32.0), atol=1e-3)
    assert torch.allclose(depth, torch.full_like(depth, 3.0), atol=1e-5)


def test_eval_ring_and_straight_down_view():
    ring = eval_ring(2.5, 45.0, 32)
    assert len(ring) == 36
    assert torch.allclose(ring.centers[:, 1], torch.zeros(36), atol=1e-5)
    top = orbit_cameras(90.0, 0.0, 2.0, 40.0, 32)
    uv, depth = top.project(torch.tensor([[0.0, 0.0, 0.0]]))
    assert torch.allclose(uv, torch.full_like(uv, 16.0), atol=1e-3) and depth.item() == pytest.approx(2.0)


def test_random_views_stay_in_ranges():
    cams = random_views(np.random.default_rng(1), 64, 32, elevation_deg=(-10, 30), distance_m=(2.0, 3.0),
                        fov_deg=(40, 60))
    dist = cams.centers.norm(dim=-1)
    assert ((dist > 2.0 - 1e-4) & (dist < 3.0 + 1e-4)).all()
    elev = torch.rad2deg(torch.asin(cams.centers[:, 1] / dist))
    assert ((elev > -10.0 - 1e-3) & (elev < 30.0 + 1e-3)).all()
    fov = torch.rad2deg(2 * torch.atan(16.0 / cams.fy))
    assert ((fov > 40.0 - 1e-3) & (fov < 60.0 + 1e-3)).all()


def test_intrinsics_round_trip_and_indexing():
    cams = paper_views(3.0, 50.0, (30, 40))
    again = Cameras.from_intrinsics(cams.world_to_cam, cams.intrinsics, 40, 30)
    assert torch.equal(again.full_proj, cams.full_proj)
    sub = cams[[0, 5]]
    assert len(sub) == 2 and torch.equal(sub.world_to_cam[1], cams.world_to_cam[5])
    assert len(cams[3]) == 1


@pytest.mark.parametrize("kwargs, field", [
    ({"distance_m": -1.0}, "distance_m"),
    ({"fov_deg": 190.0}, "fov_deg"),
    ({"size_px": 0}, "size_px"),
])
def test_bad_rig_arguments_name_the_field(kwargs, field):
    args = {"elevations_deg": 0.0, "azimuths_deg": 0.0, "distance_m": 2.0, "fov_deg": 40.0, "size_px": 32}
    args.update(kwargs)
    with pytest.raises(InvalidInput) as err:
        orbit_cameras(**args)
    assert err.value.field == field


def test_bad_extrinsics_shape_is_refused():
    with pytest.raises(InvalidInput) as err:
        Cameras(torch.eye(4), torch.ones(1), torch.ones(1), torch.ones(1), torch.ones(1), 8, 8)
    assert err.value.field == "world_to_cam"
