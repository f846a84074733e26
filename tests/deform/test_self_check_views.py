"""What the deform stage's self-check judges by: the guide's own renders only where the guide can make them; a
guidance that cannot (diffusion, a capture) leaves the Gaussians' views as the judge, and a wrong setting is named."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pipeline.deform.guidance import Guidance
from pipeline.deform.stage import judging_views
from pipeline.errors import InvalidInput
from pipeline.render.cameras import orbit_cameras
from pipeline.stage import JobParams, StageContext


def _views() -> Guidance:
    cams = orbit_cameras(0.0, 0.0, 1.2, 40.0, 16, target=(0.0, 0.7, 0.0))
    ones = torch.ones(1, 16, 16)
    return Guidance(cams, torch.rand(1, 16, 16, 3), ones, torch.zeros(1, 16, 16, 3), ones * 1.2)


@pytest.mark.parametrize("options", [{"guidance": "diffusion"}, {"guidance": "capture"}])
def test_a_guidance_without_reference_views_leaves_the_gaussians_as_the_judge(tmp_path, options):
    views = _views()
    ctx = StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt", seed=0, options=options))
    judge, source = judging_views(ctx, views, "guide")
    assert source == "gaussians" and judge is views


def test_the_embedded_guide_without_its_inputs_leaves_the_gaussians_as_the_judge(tmp_path):
    views = _views()  # no spec.json / template.ply in the folder: the guide cannot be rebuilt
    judge, source = judging_views(StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt")), views, "guide")
    assert source == "gaussians" and judge is views


def test_an_unknown_judge_is_refused_by_name(tmp_path):
    with pytest.raises(InvalidInput, match="deform.self_check_views"):
        judging_views(StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt")), _views(), "teacher")


def _figures(iou: float, normal_deg: float) -> dict[str, float]:
    return {"mask_iou": iou, "normal_error_deg": normal_deg, "error": normal_deg + 90.0 * (1.0 - iou)}


def test_worse_normals_are_forgiven_only_for_a_silhouette_gain_ten_times_larger():
    from pipeline.deform.self_check import improves

    # the real chain's pleated skirt (seed 1): a silhouette tracing the pleats' envelope, 9% farther from the truth
    assert not improves(_figures(0.990, 10.7), _figures(0.981, 10.0))
    # the capture 12 cm longer than its template (the held-out figures of tests/guidance/test_capture.py)
    assert improves(_figures(0.7718, 11.876), _figures(0.6812, 11.528))
    assert improves(_figures(0.990, 9.9), _figures(0.981, 10.0))  # better everywhere
    assert not improves(_figures(0.60, 11.0), _figures(0.70, 10.0))  # worse everywhere


def test_a_mesh_that_crosses_itself_or_the_body_never_beats_one_that_does_not():
    from pipeline.deform.self_check import improves

    clean, better = _figures(0.981, 10.0), _figures(0.995, 8.0)
    assert improves(better, clean)
    assert not improves({**better, "crosses": True}, {**clean, "crosses": False})
    assert improves({**better, "crosses": True}, {**clean, "crosses": True})  # no worse than its input
    assert improves({**better, "crosses": False}, {**clean, "crosses": True})


PX = 16
HALF_WIDTH_PX = 4.5
"""The square's edges fall on pixel centres (8 +- 4.5 = 3.5 and 12.5): its edge pixels are half covered."""


def _square_facing_the_camera(grow_px: float = 0.0):
    """A square 1 m in front of a camera at the origin (OpenCV: looking down +z), its edges on pixel centres, and
    the camera (f = PX px, principal point at the image's centre)."""
    from pipeline.render.cameras import Cameras

    a = (HALF_WIDTH_PX + grow_px) / PX
    verts = np.array([[-a, -a, 1.0], [a, -a, 1.0], [a, a, 1.0], [-a, a, 1.0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    cams = Cameras(torch.eye(4)[None], torch.tensor([float(PX)]), torch.tensor([float(PX)]),
                   torch.tensor([PX / 2]), torch.tensor([PX / 2]), PX, PX)
    return verts, faces, cams


def _true_coverage(samples_per_side: int) -> torch.Tensor:
    """The square's coverage of each pixel, counted by hand on ``samples_per_side``-squared sample points (as the
    embedded guide measures its teacher's alpha), per axis: a sample at ``u`` is in when 3.5 <= u < 12.5."""
    offsets = (np.arange(samples_per_side) + 0.5) / samples_per_side
    u = np.arange(PX)[:, None] + offsets[None, :]
    lo, hi = PX / 2 - HALF_WIDTH_PX, PX / 2 + HALF_WIDTH_PX
    per_axis = ((u >= lo) & (u < hi)).mean(axis=1)
    return torch.tensor(np.outer(per_axis, per_axis), dtype=torch.float32)[None]


def _views_of(alpha: torch.Tensor, cams) -> Guidance:
    normals = torch.zeros(1, PX, PX, 3)
    normals[..., 2] = -1.0 * (alpha > 0)
    return Guidance(cams, torch.zeros(1, PX, PX, 3), alpha, normals, None)


def test_the_teachers_own_surface_covers_its_alpha_exactly():
    """The mask IoU of a mesh against views of that same mesh is 1, the half-covered edge pixels (alpha 0.5 at
    2x2 samples) counted alike on both sides (the sewn cargo trousers' teacher surface scored 0.969 against its
    own views when each mask was thresholded at 0.5)."""
    from pipeline.deform.self_check import view_agreement

    verts, faces, cams = _square_facing_the_camera()
    alpha = _true_coverage(2)
    assert sorted(set(alpha.flatten().tolist())) == [0.0, 0.25, 0.5, 1.0]  # the edge pixels are half covered
    figures = view_agreement(verts, faces, _views_of(alpha, cams))
    assert figures["mask_iou"] == 1.0
    assert figures["normal_error_deg"] < 0.01


def test_a_mesh_half_a_pixel_larger_than_the_views_loses_what_it_overhangs():
    """Grown by half a pixel per side, the square covers the edge pixels whole: the IoU is the true area ratio,
    9^2 / 10^2 (the views' square is 9 px across, the mesh's 10); thresholded masks made it 8^2 / 10^2, the
    views' half-covered rim counted as the mesh's overhang."""
    from pipeline.deform.self_check import view_agreement

    verts, faces, cams = _square_facing_the_camera(grow_px=0.5)
    figures = view_agreement(verts, faces, _views_of(_true_coverage(2), cams))
    assert figures["mask_iou"] == pytest.approx(81 / 100, abs=1e-6)


def test_a_binary_mask_is_matched_at_pixel_centres():
    """A binary mask (views.npz's thresholded opacity, a rasterised known garment) is one sample a pixel: a square
    against the pixels whose centres it covers scores 1; grown by a pixel per side it covers 12 x 12 centres where
    the mask has 10 x 10. (Edges a quarter pixel off the centres: no sample lies on an edge.)"""
    from pipeline.deform.self_check import view_agreement

    binary = torch.zeros(1, PX, PX)
    binary[0, 3:13, 3:13] = 1.0  # centres 3.5 .. 12.5, inside the square's edges at 8 +- 4.75
    verts, faces, cams = _square_facing_the_camera(grow_px=0.25)
    assert view_agreement(verts, faces, _views_of(binary, cams))["mask_iou"] == 1.0
    grown, faces, cams = _square_facing_the_camera(grow_px=1.25)
    assert view_agreement(grown, faces, _views_of(binary, cams))["mask_iou"] == pytest.approx(100 / 144, abs=1e-4)  # figures to 4 places
