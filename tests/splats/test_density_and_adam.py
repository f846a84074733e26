"""RowAdam against torch's Adam, row surgery, density control and the template initialisation."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
import trimesh

from garment_fixtures import skirt_tube
from pipeline.presets import PRESETS, SplatsConfig
from pipeline.splats.adam import RowAdam
from pipeline.splats.densify import GradientStats, densify_and_prune, reset_opacity
from pipeline.splats.gaussians import GaussianSet, init_from_template


def test_row_adam_matches_torch_adam():
    torch.manual_seed(0)
    target = torch.randn(5, 3)
    ours = {"x": torch.zeros(5, 3)}
    ref = torch.zeros(5, 3, requires_grad=True)
    adam = RowAdam(ours, {"x": 0.05}, eps=1e-8)
    ref_opt = torch.optim.Adam([ref], lr=0.05, eps=1e-8)
    for _ in range(20):
        adam.zero_grad()
        ((ours["x"] - target) ** 2).sum().backward()
        adam.step()
        ref_opt.zero_grad()
        ((ref - target) ** 2).sum().backward()
        ref_opt.step()
    assert torch.allclose(ours["x"], ref.detach(), atol=1e-6)


def test_resize_keeps_moments_of_kept_rows_and_zeroes_new_ones():
    adam = RowAdam({"x": torch.arange(8.0).reshape(4, 2)}, {"x": 0.1})
    adam.params["x"].sum().backward()
    adam.step()
    before = adam.exp_avg["x"].clone()
    keep = torch.tensor([True, False, True, True])
    new = adam.resize(keep, {"x": torch.full((2, 2), 9.0)})
    assert new["x"].shape == (5, 2) and new["x"].requires_grad
    assert torch.equal(adam.exp_avg["x"][:3], before[keep])
    assert torch.count_nonzero(adam.exp_avg["x"][3:]) == 0
    assert torch.equal(new["x"][3:], torch.full((2, 2), 9.0))


def _set(n: int, scale: float) -> GaussianSet:
    return GaussianSet(
        means=torch.rand(n, 3), log_scales=torch.full((n, 3), float(np.log(scale))),
        quats=torch.tensor([[1.0, 0, 0, 0]]).repeat(n, 1), opacity_logits=torch.full((n,), 2.0),
        colors=torch.rand(n, 3),
    )


def test_densify_clones_small_splits_large_and_prunes_faint():
    g = _set(6, 0.001)
    with torch.no_grad():
        g.log_scales[3:5] = float(np.log(0.05))  # large: split
        g.opacity_logits[5] = -6.0  # faint: pruned
    adam = RowAdam(g.tensors(), {k: 0.01 for k in g.tensors()})
    stats = GradientStats(total=torch.tensor([1.0, 0.0, 1.0, 1.0, 0.0, 0.0]), seen=torch.ones(6))
    counts = densify_and_prune(adam, g, stats, grad_threshold=0.5, min_opacity=0.05, extent_m=1.0,
                               max_count=100, generator=torch.Generator().manual_seed(0))
    assert counts == {"cloned": 2, "split": 1, "pruned": 1}
    # 6 - split original - pruned + 2 clones + 2 halves of the split
    assert len(g) == 6 - 1 - 1 + 2 + 2
    assert np.isclose(float(g.scales[-1, 0].detach()), 0.05 / 1.6, rtol=1e-4)
    assert all(t.shape[0] == len(g) for t in adam.params.values())


def test_densify_respects_the_budget():
    g = _set(10, 0.001)
    adam = RowAdam(g.tensors(), {k: 0.01 for k in g.tensors()})
    stats = GradientStats(total=torch.linspace(1, 2, 10), seen=torch.ones(10))
    densify_and_prune(adam, g, stats, 0.5, 0.05, 1.0, max_count=13, generator=torch.Generator())
    assert len(g) == 13


def test_opacity_reset_caps_opacities():
    g = _set(4, 0.01)
    adam = RowAdam(g.tensors(), {k: 0.01 for k in g.tensors()})
    reset_opacity(adam, g, 0.3)
    assert float(g.opacities.max()) <= 0.3 + 1e-6


def test_initial_gaussians_lie_on_the_template_facing_along_its_normal():
    verts, faces, _ = skirt_tube()
    g, points, normals, spacing = init_from_template(verts, faces, 3000, jitter_m=0.001, seed=0)
    mesh = trimesh.Trimesh(verts, faces, process=False)
    _, dist, _ = trimesh.proximity.closest_point(mesh, g.means.numpy().astype(np.float64))
    assert np.percentile(dist, 99) < 0.005
    assert 0.005 < spacing < 0.03
    from pipeline.render.gaussian_project import quat_to_rotmat

    rot = quat_to_rotmat(g.quats)
    shortest = rot[torch.arange(len(g)), :, g.scales.argmin(dim=1)].numpy()
    assert np.median(np.abs((shortest * normals).sum(-1))) > 0.99


def test_a_schedule_without_a_start_for_each_size_is_refused():
    for preset in PRESETS.values():  # every shipped preset reaches each of its sizes
        assert len(preset.splats.resolution_schedule_px) == len(preset.splats.resolution_steps_at)
    with pytest.raises(ValueError, match="resolution_steps_at"):
        dataclasses.replace(SplatsConfig(), resolution_schedule_px=(64, 128, 256))
