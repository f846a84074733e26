"""Normal estimators: the embedded one (Gaussian normals) and Marigold from a tiny random pipeline on disk."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pipeline.errors import InvalidInput
from pipeline.normals.base import NormalInputs, camera_to_world_normals
from pipeline.normals.registry import NORMALS, normals_from_job
from pipeline.render.cameras import orbit_cameras


def _cams(n: int = 2, size: int = 24):
    return orbit_cameras(np.zeros(n), np.linspace(0, 90, n), 2.0, 40.0, size, target=(0.0, 0.7, 0.0))


def test_registry_lists_both_and_refuses_unknown_names_and_options():
    assert set(NORMALS.names()) == {"embedded", "marigold"}
    with pytest.raises(InvalidInput) as err:
        normals_from_job({"normals": "metric3d"})
    assert err.value.field == "normals"
    with pytest.raises(InvalidInput) as err:
        normals_from_job({"normals.min_alhpa": "0.1"})
    assert err.value.field == "normals.min_alhpa"


def test_marigold_without_a_model_folder_names_the_option(monkeypatch):
    monkeypatch.delenv("GARMENTDREAMER_MARIGOLD_MODEL_DIR", raising=False)
    with pytest.raises(InvalidInput) as err:
        normals_from_job({"normals": "marigold"})
    assert err.value.field == "normals.model_dir"


def test_embedded_normalises_rendered_normals_and_blanks_the_background():
    cams = _cams()
    rendered = torch.zeros(2, 24, 24, 3)
    rendered[:, :12, :, 2] = 0.5  # half-opaque, pointing +z
    alpha = torch.zeros(2, 24, 24)
    alpha[:, :12] = 0.5
    out = normals_from_job({}).estimate(NormalInputs(cams, torch.rand(2, 24, 24, 3), alpha, rendered))
    assert torch.allclose(out[:, :12, :, 2], torch.ones(2, 12, 24))
    assert torch.count_nonzero(out[:, 12:]) == 0


def test_camera_frame_towards_the_camera_maps_to_the_world_direction_of_the_camera():
    cams = _cams()
    towards_cv = torch.zeros(2, 1, 1, 3)
    towards_cv[..., 2] = -1.0  # OpenCV: -z points back at the camera
    world = camera_to_world_normals(towards_cv, cams)[:, 0, 0]
    expected = torch.nn.functional.normalize(cams.centers - torch.tensor([0.0, 0.7, 0.0]), dim=-1)
    assert torch.allclose(world, expected, atol=1e-5)


@pytest.fixture(scope="module")
def tiny_marigold_dir(tmp_path_factory):
    pytest.importorskip("diffusers")
    from tiny_diffusion_models import build_tiny_marigold_normals

    return build_tiny_marigold_normals(tmp_path_factory.mktemp("marigold"))


def test_marigold_loads_offline_and_returns_world_unit_normals(tiny_marigold_dir):
    estimator = normals_from_job({"normals": "marigold", "normals.model_dir": str(tiny_marigold_dir),
                                  "normals.steps": "1", "normals.processing_px": "32"})
    cams = _cams(size=40)
    alpha = torch.zeros(2, 40, 40)
    alpha[:, 5:35, 5:35] = 1.0
    out = estimator.estimate(NormalInputs(cams, torch.rand(2, 40, 40, 3), alpha))
    assert out.shape == (2, 40, 40, 3) and torch.isfinite(out).all()
    inside = out[alpha >= 0.5]
    assert torch.allclose(inside.norm(dim=-1), torch.ones(len(inside)), atol=1e-4)
    assert torch.count_nonzero(out[alpha < 0.5]) == 0
    # World normals are Marigold's camera-frame prediction (x right, y up, z to the viewer) turned by each camera.
    rgb = torch.rand(2, 40, 40, 3, generator=torch.Generator().manual_seed(1))
    world = estimator.estimate(NormalInputs(cams, rgb, torch.ones(2, 40, 40)))
    cam_pred = estimator.predict_camera_normals(rgb) * torch.tensor([1.0, -1.0, -1.0])
    assert torch.allclose(world, camera_to_world_normals(cam_pred, cams), atol=1e-4)
