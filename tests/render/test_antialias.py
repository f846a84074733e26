import math

import numpy as np
import pytest
import torch

from pipeline.render.antialias import antialias, mesh_topology
from pipeline.render.cameras import orbit_cameras
from pipeline.render.mesh_raster import interpolate, rasterize
from pipeline.render.mesh_views import render_mask
from tests.render.scenes import front_camera, icosphere


def _rotated_square(half_m: float, angle_rad: float) -> tuple[torch.Tensor, torch.Tensor]:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    corners = torch.tensor([[-half_m, -half_m], [half_m, -half_m], [half_m, half_m], [-half_m, half_m]],
                           dtype=torch.float64)
    xy = corners @ torch.tensor([[c, s], [-s, c]], dtype=torch.float64)
    verts = torch.cat([xy, torch.zeros(4, 1, dtype=torch.float64)], dim=1)
    return verts, torch.tensor([[0, 1, 2], [0, 2, 3]])


def test_mask_area_and_its_scale_gradient_match_geometry():
    """d(area)/d(scale) = 2 area / scale: counting an edge in both pair directions would double it."""
    cams = front_camera(128)
    verts, faces = _rotated_square(0.3, 0.5)
    scale = torch.tensor(1.0, dtype=torch.float64, requires_grad=True)
    mask = render_mask(verts * scale, faces, cams)
    area_px = (2 * 0.3 * cams.fy.item() / 2.0) ** 2
    hard = rasterize(verts, faces, cameras=cams).coverage.sum().item()
    assert abs(mask.sum().item() - area_px) < 0.5 < abs(hard - area_px)
    mask.sum().backward()
    assert abs(scale.grad.item() - 2 * area_px) < 0.03 * 2 * area_px


def test_sphere_mask_matches_supersampled_coverage():
    verts, faces = icosphere(3, 0.4, dtype=torch.float64)
    elev, azim = [-30.0, 30.0, 0.0], [7.0, 97.0, 200.0]
    cams = orbit_cameras(elev, azim, 2.0, 45.0, 64)
    fine = orbit_cameras(elev, azim, 2.0, 45.0, 512)
    true = rasterize(verts, faces, cameras=fine).coverage.reshape(3, 64, 8, 64, 8).mean((2, 4))
    mask = render_mask(verts, faces, cams)
    hard = rasterize(verts, faces, cameras=cams).coverage
    aa_err = (mask - true).abs().sum().item()
    hard_err = (hard - true).abs().sum().item()
    assert aa_err < 0.5 * hard_err
    assert abs((mask - true).sum().item()) < 1.5  # total area, px, over 3 views
    assert ((mask >= 0) & (mask <= 1)).all()


def test_mask_gradient_matches_finite_differences():
    torch.manual_seed(1)
    verts, faces = icosphere(0, 0.45, dtype=torch.float64)
    verts = verts * torch.tensor([1.0, 0.8, 0.9], dtype=torch.float64)
    cams = orbit_cameras([15.0, -20.0], [20.0, 130.0], 2.0, 45.0, 24)
    topology = mesh_topology(faces)
    yy, xx = torch.meshgrid(torch.linspace(-1, 1, 24), torch.linspace(-1, 1, 24), indexing="ij")
    weights = torch.stack([torch.sin(2 * xx + 1) + yy, torch.cos(3 * yy) - xx]).double()

    def loss(v: torch.Tensor) -> torch.Tensor:
        return (render_mask(v, faces, cams, topology=topology) * weights).sum()

    v = verts.clone().requires_grad_(True)
    loss(v).backward()
    eps = 1e-5
    fd = torch.zeros_like(verts)
    for i in range(verts.shape[0]):
        for k in range(3):
            plus, minus = verts.clone(), verts.clone()
            plus[i, k] += eps
            minus[i, k] -= eps
            fd[i, k] = (loss(plus) - loss(minus)) / (2 * eps)
    assert v.grad.abs().max() > 1.0
    rel = (v.grad - fd).norm() / fd.norm()
    assert rel < 0.03
    assert torch.nn.functional.cosine_similarity(v.grad.flatten(), fd.flatten(), dim=0) > 0.999


def test_antialias_blends_colours_across_an_occluding_edge():
    """A red square in front of a blue one: edge pixels mix the two and the interior stays pure."""
    cams = front_camera(32)
    front_v, faces = _rotated_square(0.2, 0.3)
    front_v[:, 2] = 0.3
    back_v, _ = _rotated_square(0.6, 0.0)
    verts = torch.cat([front_v, back_v])
    all_faces = torch.cat([faces, faces + 4])
    colors = torch.tensor([[1.0, 0, 0]] * 4 + [[0, 0, 1.0]] * 4, dtype=torch.float64)
    raster = rasterize(verts, all_faces, cameras=cams)
    shaded = interpolate(colors, raster)
    out = antialias(shaded, raster)
    mixed = (out[..., 0] > 0.01) & (out[..., 2] > 0.01)
    assert mixed.sum() > 20
    inner = out[0, 8:24, 8:24]  # inside the blue square: only red/blue blends, which keep r + b = 1
    assert torch.allclose(inner.sum(-1), torch.ones(16, 16, dtype=torch.float64))
    assert out[0, 16, 16, 0].item() == pytest.approx(1.0) and out[0, 9, 9, 2].item() == pytest.approx(1.0)


def test_silhouette_fit_reaches_iou_097():
    """A sphere fitted to 6 masks of an offset ellipsoid by Adam on vertex offsets (paper's coarse stage)."""
    torch.manual_seed(0)
    verts0, faces = icosphere(3, 0.4)
    target_v, target_f = icosphere(4, 1.0)
    target_v = target_v * torch.tensor([0.55, 0.35, 0.3]) + torch.tensor([0.05, 0.0, 0.0])
    cams = orbit_cameras(np.repeat([-30.0, 30.0], 3), np.tile([0.0, 120.0, 240.0], 2) + np.repeat([0, 60], 3),
                         2.0, 45.0, 64)
    target = rasterize(target_v, target_f, cameras=cams).coverage
    topology = mesh_topology(faces)
    edges = torch.from_numpy(topology.edges).long()
    degree = torch.zeros(len(verts0)).index_add(0, edges.reshape(-1), torch.ones(edges.numel()))

    def laplacian(v: torch.Tensor) -> torch.Tensor:
        neighbours = torch.zeros_like(v).index_add(0, edges[:, 0], v[edges[:, 1]])
        neighbours = neighbours.index_add(0, edges[:, 1], v[edges[:, 0]])
        return v - neighbours / degree[:, None]

    def iou(v: torch.Tensor) -> float:
        mask = rasterize(v.detach(), faces, cameras=cams).coverage > 0.5
        return ((mask & (target > 0.5)).sum() / (mask | (target > 0.5)).sum()).item()

    offset = torch.zeros_like(verts0, requires_grad=True)
    optimizer = torch.optim.Adam([offset], lr=0.005)
    start_iou = iou(verts0)
    for _ in range(100):
        optimizer.zero_grad()
        v = verts0 + offset
        mask = render_mask(v, faces, cams, topology=topology)
        loss = ((mask - target) ** 2).mean() + 5.0 * (laplacian(v) ** 2).sum(-1).mean()
        loss.backward()
        optimizer.step()
    assert start_iou < 0.8
    assert iou(verts0 + offset) >= 0.97


def test_several_images_of_one_raster_share_one_pair_search(monkeypatch):
    """Mask and colours antialiased on one raster match the same calls on fresh rasters, gradients included."""
    import sys

    module = sys.modules["pipeline.render.antialias"]
    searches = []
    search = module._find_pairs
    monkeypatch.setattr(module, "_find_pairs", lambda *args: searches.append(1) or search(*args))
    verts, faces = icosphere(2, 0.45, dtype=torch.float64)
    cams = orbit_cameras([15.0, -20.0], [20.0, 130.0], 2.0, 45.0, 32)
    topology = mesh_topology(faces)
    colours = torch.rand(len(verts), 3, generator=torch.Generator().manual_seed(5), dtype=torch.float64)

    def images(shared: bool) -> tuple[torch.Tensor, torch.Tensor]:
        v = verts.clone().requires_grad_(True)
        first = rasterize(v, faces, cameras=cams)
        second = first if shared else rasterize(v, faces, cameras=cams)
        mask = antialias(first.coverage[..., None], first, topology=topology)
        shaded = antialias(interpolate(colours, second), second, topology=topology)
        (mask.sum() + (shaded * torch.linspace(-1, 1, 3, dtype=torch.float64)).sum()).backward()
        return torch.cat([mask, shaded], -1), v.grad

    shared_out, shared_grad = images(True)
    assert len(searches) == 1
    fresh_out, fresh_grad = images(False)
    assert len(searches) == 3
    assert torch.equal(shared_out, fresh_out)
    assert shared_grad.abs().max() > 0.1 and torch.allclose(shared_grad, fresh_grad, atol=1e-12)
