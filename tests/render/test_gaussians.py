import math

import pytest
import torch

from pipeline.errors import InvalidInput, OptionalDependencyMissing
from pipeline.render.cameras import orbit_cameras
from pipeline.render.gaussian_project import FILTER_PX2, rgb_to_sh_dc
from pipeline.render.gaussians import render_gaussians, render_gaussians_reference


def random_gaussians(n: int, seed: int = 0, dtype=torch.float64, sh_coeffs: int = 0):
    gen = torch.Generator().manual_seed(seed)
    means = (torch.rand(n, 3, generator=gen, dtype=dtype) - 0.5) * 0.8
    quats = torch.randn(n, 4, generator=gen, dtype=dtype)
    scales = torch.rand(n, 3, generator=gen, dtype=dtype) * 0.06 + 0.01
    opacities = torch.rand(n, generator=gen, dtype=dtype) * 0.9 + 0.05
    if sh_coeffs:
        colors = torch.randn(n, sh_coeffs, 3, generator=gen, dtype=dtype) * 0.3
    else:
        colors = torch.rand(n, 3, generator=gen, dtype=dtype)
    return [means, quats, scales, opacities, colors]


def _weighted_loss(out: dict, weights: dict) -> torch.Tensor:
    return sum((out[key] * weights[key]).sum() for key in out)


@pytest.mark.parametrize("elevations, azimuths, size, sh_coeffs", [
    ([0.0], [0.0], (24, 24), 0),
    ([0.0, 30.0, -40.0], [0.0, 120.0, 250.0], (20, 36), 0),
    ([10.0, -15.0], [45.0, 300.0], (33, 17), 16),
])
def test_forward_and_gradients_match_the_torch_reference(elevations, azimuths, size, sh_coeffs):
    cams = orbit_cameras(elevations, azimuths, 2.0, 45.0, size)
    params = random_gaussians(150, seed=len(elevations), sh_coeffs=sh_coeffs)
    fast = [p.clone().requires_grad_(True) for p in params]
    slow = [p.clone().requires_grad_(True) for p in params]
    out = render_gaussians(*fast, cams, background=(0.1, 0.5, 0.9))
    ref = render_gaussians_reference(*slow, cams, background=(0.1, 0.5, 0.9))
    assert out["rgb"].shape == (len(cams), size[0], size[1], 3)
    assert out["alpha"].max() > 0.9 and out["alpha"].min() < 0.1
    for key in ("rgb", "alpha", "depth", "normal"):
        assert torch.allclose(out[key], ref[key], atol=1e-10), key
    weights = {key: torch.randn_like(value) for key, value in out.items()}
    _weighted_loss(out, weights).backward()
    _weighted_loss(ref, weights).backward()
    for name, a, b in zip(("means", "quats", "scales", "opacities", "colors"), fast, slow):
        assert b.grad.abs().max() > 0, name
        assert torch.allclose(a.grad, b.grad, rtol=1e-7, atol=1e-9), name


def test_gradients_match_finite_differences():
    cams = orbit_cameras([0.0, 35.0], [0.0, 60.0], 1.5, 50.0, 14)
    params = random_gaussians(6, seed=3)
    params[0] = params[0] * 0.5
    params[2] = params[2] + 0.05
    weights = None

    def loss(*p):
        out = render_gaussians(*p, cams, background=(0.3, 0.2, 0.1))
        return _weighted_loss(out, weights)

    out = render_gaussians(*params, cams)
    weights = {key: torch.randn(value.shape, generator=torch.Generator().manual_seed(7), dtype=value.dtype)
               for key, value in out.items()}
    leaves = [p.clone().requires_grad_(True) for p in params]
    loss(*leaves).backward()
    eps = 1e-6
    for index, name in enumerate(("means", "quats", "scales", "opacities", "colors")):
        numeric = torch.zeros_like(params[index])
        flat = numeric.view(-1)
        for j in range(flat.numel()):
            plus = [p.clone() for p in params]
            minus = [p.clone() for p in params]
            plus[index].view(-1)[j] += eps
            minus[index].view(-1)[j] -= eps
            flat[j] = (loss(*plus) - loss(*minus)) / (2 * eps)
        assert numeric.abs().max() > 1e-3, name
        assert torch.allclose(leaves[index].grad, numeric, rtol=1e-4, atol=1e-5), name


def test_flat_gaussian_facing_the_camera():
    """One disc-like Gaussian at the origin seen from +Z: its peak alpha, depth and normal are known."""
    cams = orbit_cameras(0.0, 0.0, 2.0, 40.0, 33)
    means = torch.zeros(1, 3, dtype=torch.float64)
    quats = torch.tensor([[1.0, 0.0, 0.0, 0.0]], dtype=torch.float64)
    scales = torch.tensor([[0.05, 0.05, 0.001]], dtype=torch.float64)
    out = render_gaussians(means, quats, scales, torch.tensor([0.8], dtype=torch.float64),
                           torch.tensor([[1.0, 0.5, 0.0]], dtype=torch.float64), cams)
    sigma_px = 0.05 * cams.fy.item() / 2.0
    var_px2 = sigma_px**2 + FILTER_PX2["antialiased"]
    # Pixel (16, 16)'s centre is the projected mean: its alpha is the opacity times the filter's compensation,
    # sqrt(det(Sigma) / det(Sigma + s I)) = sigma^2 / (sigma^2 + s) for a round Gaussian.
    peak = 0.8 * sigma_px**2 / var_px2
    assert out["alpha"][0, 16, 16].item() == pytest.approx(peak, rel=1e-7)
    assert out["rgb"][0, 16, 16].tolist() == pytest.approx([peak, 0.5 * peak, 0.0], rel=1e-7)
    # Two pixels right: the 2D variance is sigma^2 plus the pixel filter's.
    off = out["alpha"][0, 16, 18].item()
    assert off == pytest.approx(peak * math.exp(-0.5 * 4 / var_px2), rel=1e-6)
    # Beyond 3 sigma the Gaussian is cut off.
    assert out["alpha"][0, 16, 21].item() == 0.0
    covered = out["alpha"][0] > 1e-3
    assert torch.allclose(out["depth"][0][covered], torch.full_like(out["depth"][0][covered], 2.0), atol=1e-9)
    normal = out["normal"][0, 16, 16] / out["alpha"][0, 16, 16]
    assert normal.tolist() == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)


def test_opaque_stack_terminates_early_and_shows_the_front():
    cams = orbit_cameras(0.0, 0.0, 2.0, 40.0, 17)  # odd size: pixel (8, 8)'s centre is on the axis
    n = 30
    means = torch.zeros(n, 3)
    means[:, 2] = torch.linspace(0.3, -0.3, n)  # index 0 nearest the camera
    quats = torch.tensor([[1.0, 0, 0, 0]]).repeat(n, 1)
    scales = torch.full((n, 3), 0.2)
    colors = torch.zeros(n, 3)
    colors[0] = torch.tensor([0.0, 1.0, 0.0])
    colors[1:] = torch.tensor([1.0, 0.0, 0.0])
    out = render_gaussians(means, quats, scales, torch.full((n,), 0.95), colors, cams)
    # Each layer's peak alpha: 0.95 times the pixel filter's compensation sigma^2 / (sigma^2 + s) at its depth.
    sigma_px = 0.2 * cams.fy.item() / (2.0 - means[:3, 2].double())
    a = (0.95 * sigma_px**2 / (sigma_px**2 + FILTER_PX2["antialiased"])).tolist()
    # T after k layers is about 0.05^k: the fourth (~6e-6 < 1e-4) and everything behind it is never composited.
    assert out["alpha"][0, 8, 8].item() == pytest.approx(1 - (1 - a[0]) * (1 - a[1]) * (1 - a[2]), abs=1e-6)
    red = (1 - a[0]) * (a[1] + (1 - a[1]) * a[2])
    assert out["rgb"][0, 8, 8].tolist() == pytest.approx([red, a[0], 0.0], abs=1e-6)


def test_sh_degree_zero_matches_plain_colours():
    cams = orbit_cameras([0.0, 20.0], [0.0, 90.0], 2.0, 45.0, 20)
    means, quats, scales, opacities, rgb = random_gaussians(40, seed=5)
    plain = render_gaussians(means, quats, scales, opacities, rgb, cams)
    sh = render_gaussians(means, quats, scales, opacities, rgb_to_sh_dc(rgb)[:, None, :], cams)
    assert torch.allclose(plain["rgb"], sh["rgb"], atol=1e-12)


def test_fit_random_gaussians_to_a_target_image_reaches_30_db():
    torch.manual_seed(0)
    cams = orbit_cameras([0.0, 25.0], [0.0, 40.0], 2.0, 45.0, 40)
    target = render_gaussians(*random_gaussians(60, seed=11, dtype=torch.float32), cams,
                              background=(1.0, 1.0, 1.0))["rgb"].detach()
    means, quats, scales, opacities, colors = random_gaussians(300, seed=12, dtype=torch.float32)
    raw = {
        "means": means.requires_grad_(True),
        "quats": quats.requires_grad_(True),
        "log_scales": torch.log(scales * 0.7).requires_grad_(True),
        "logit_opacity": torch.logit(opacities.clamp(0.05, 0.95)).requires_grad_(True),
        "colors": torch.logit(colors.clamp(0.05, 0.95)).requires_grad_(True),
    }
    lrs = {"means": 0.005, "quats": 0.02, "log_scales": 0.02, "logit_opacity": 0.05, "colors": 0.05}
    optimizer = torch.optim.Adam([{"params": [raw[k]], "lr": lrs[k]} for k in raw])

    def render() -> torch.Tensor:
        return render_gaussians(raw["means"], raw["quats"], raw["log_scales"].exp(),
                                torch.sigmoid(raw["logit_opacity"]), torch.sigmoid(raw["colors"]), cams,
                                background=(1.0, 1.0, 1.0))["rgb"]

    start_mse = (render() - target).square().mean().item()
    for _ in range(300):
        optimizer.zero_grad()
        loss = (render() - target).abs().mean()
        loss.backward()
        optimizer.step()
    mse = (render() - target).square().mean().item()
    psnr = -10 * math.log10(mse)
    assert start_mse > 0.01
    assert psnr >= 30.0, psnr


@pytest.mark.parametrize("index, field, bad", [
    (0, "means", torch.zeros(4, 2)),
    (1, "quats", torch.zeros(4, 3)),
    (3, "opacities", torch.zeros(4, 1)),
    (4, "colors", torch.zeros(4, 5, 3)),
])
def test_bad_shapes_name_the_field(index, field, bad):
    params = random_gaussians(4, dtype=torch.float32)
    params[index] = bad
    with pytest.raises(InvalidInput) as err:
        render_gaussians(*params, orbit_cameras(0.0, 0.0, 2.0, 45.0, 8))
    assert err.value.field == field


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the refusal on machines without CUDA")
def test_cuda_backend_without_cuda_is_refused_clearly():
    with pytest.raises(OptionalDependencyMissing) as err:
        render_gaussians(*random_gaussians(4, dtype=torch.float32), orbit_cameras(0.0, 0.0, 2.0, 45.0, 8),
                         backend="cuda")
    assert err.value.field == "backend"


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA + gsplat")
def test_cuda_backend_matches_cpu():
    pytest.importorskip("gsplat")
    cams = orbit_cameras([0.0, 30.0], [0.0, 90.0], 2.0, 45.0, 32)
    params = random_gaussians(200, dtype=torch.float32)
    cpu = render_gaussians(*params, cams)
    gpu = render_gaussians(*[p.cuda() for p in params], cams.to("cuda"))
    assert torch.allclose(gpu["alpha"].cpu(), cpu["alpha"], atol=2e-3)
    assert torch.allclose(gpu["rgb"].cpu(), cpu["rgb"], atol=2e-3)


def test_empty_cloud_and_gaussians_behind_the_camera_render_background():
    cams = orbit_cameras(0.0, 0.0, 2.0, 45.0, 16)
    empty = render_gaussians(torch.zeros(0, 3), torch.zeros(0, 4), torch.zeros(0, 3), torch.zeros(0),
                             torch.zeros(0, 3), cams, background=(1.0, 0.5, 0.0))
    assert torch.equal(empty["rgb"], torch.tensor([1.0, 0.5, 0.0]).expand(1, 16, 16, 3))
    behind = torch.tensor([[0.0, 0.0, 3.0]], requires_grad=True)  # the camera sits at z = 2
    out = render_gaussians(behind, torch.tensor([[1.0, 0, 0, 0]]), torch.full((1, 3), 0.1), torch.tensor([0.5]),
                           torch.ones(1, 3), cams)
    out["rgb"].sum().backward()
    assert out["alpha"].sum() == 0 and torch.equal(behind.grad, torch.zeros(1, 3))


@pytest.mark.parametrize("mode", ["antialiased", "classic"])
def test_numba_projection_matches_the_torch_twin_on_and_off_screen(mode):
    """The fused projection kernel against ``project_gaussians`` + ``facing_normals``, values and gradients.

    Spread wide so that some Gaussians sit beyond the clamped frustum (3DGS's 1.3x), some behind the camera.
    """
    from pipeline.render.gaussian_project import facing_normals, project_gaussians
    from pipeline.render.gaussians import _Project

    cams = orbit_cameras([0.0, 40.0], [0.0, 200.0], 1.2, 45.0, (20, 28))
    means, quats, scales, _, colors = random_gaussians(400, seed=9)
    means = means * 4.0
    leaves = [t.clone().requires_grad_(True) for t in (means, quats, scales, colors)]
    twin = [t.clone().requires_grad_(True) for t in (means, quats, scales, colors)]
    rgb = leaves[3][None].expand(len(cams), -1, -1)
    means2d, conics, features, radii, order = _Project.apply(leaves[0], leaves[1], leaves[2], rgb, cams,
                                                             FILTER_PX2[mode])
    ref = project_gaussians(twin[0], twin[1], twin[2], cams, mode)
    ref_features = torch.cat([twin[3][None].expand(len(cams), -1, -1), ref.depths[..., None],
                              facing_normals(twin[0], twin[1], twin[2], cams)], dim=-1)
    assert torch.equal(radii, ref.radii)
    drawn = radii > 0
    assert 0 < int(drawn.sum()) < drawn.numel()
    assert not drawn[ref.depths <= cams.near_m].any()
    # Some drawn Gaussians are clamped: their centre projects beyond 1.3x the half-width.
    assert ((ref.means2d[..., 0] - 14.0).abs() > 1.3 * 14.0)[drawn].any()
    assert torch.allclose(means2d[drawn], ref.means2d[drawn], atol=1e-10)
    assert torch.allclose(conics[drawn], ref.conics[drawn], rtol=1e-10, atol=1e-12)
    assert torch.allclose(features, ref_features, atol=1e-12)
    key = torch.where(drawn, ref.depths, torch.full_like(ref.depths, math.inf))
    assert torch.equal(order, torch.argsort(key, dim=1, stable=True))
    gen = torch.Generator().manual_seed(4)
    w = [torch.randn(t.shape, generator=gen, dtype=t.dtype) * drawn[..., None] for t in (means2d, conics, features)]
    ((means2d * w[0]).sum() + (conics * w[1]).sum() + (features * w[2]).sum()).backward()
    ((ref.means2d * w[0]).sum() + (ref.conics * w[1]).sum() + (ref_features * w[2]).sum()).backward()
    for name, a, b in zip(("means", "quats", "scales", "colors"), leaves, twin):
        assert b.grad.abs().max() > 0, name
        assert torch.allclose(a.grad, b.grad, rtol=1e-8, atol=1e-10), name


@pytest.mark.parametrize("renderer", [render_gaussians, render_gaussians_reference])
def test_pixel_filter_keeps_a_small_gaussians_ink(renderer):
    """The filter widens a small Gaussian but dims it to match: summed over the image, a lone Gaussian's alpha is
    its unfiltered integral 2 pi sigma^2 opacity, not the wider blob's (+10% here). The 1% tolerance covers the
    3-sigma cut-off (-1.1%) and sampling at pixel centres."""
    cams = orbit_cameras(0.0, 0.0, 2.0, 40.0, 33)
    sigma_px = 0.8
    sigma_m = sigma_px * 2.0 / cams.fy.item()
    out = renderer(torch.zeros(1, 3, dtype=torch.float64), torch.tensor([[1.0, 0.0, 0.0, 0.0]], dtype=torch.float64),
                   torch.tensor([[sigma_m, sigma_m, 1e-5]], dtype=torch.float64),
                   torch.tensor([0.5], dtype=torch.float64), torch.ones(1, 3, dtype=torch.float64), cams)
    assert out["alpha"][0].sum().item() == pytest.approx(0.5 * 2 * math.pi * sigma_px**2, rel=1e-2)


def test_classic_mode_is_3dgs_dilation_without_compensation_and_bad_modes_are_named():
    cams = orbit_cameras(0.0, 0.0, 2.0, 40.0, 33)
    args = (torch.zeros(1, 3, dtype=torch.float64), torch.tensor([[1.0, 0.0, 0.0, 0.0]], dtype=torch.float64),
            torch.tensor([[0.05, 0.05, 0.001]], dtype=torch.float64), torch.tensor([0.8], dtype=torch.float64),
            torch.ones(1, 3, dtype=torch.float64), cams)
    out = render_gaussians(*args, rasterize_mode="classic")
    sigma_px = 0.05 * cams.fy.item() / 2.0
    assert out["alpha"][0, 16, 16].item() == pytest.approx(0.8, rel=1e-9)
    assert out["alpha"][0, 16, 18].item() == pytest.approx(0.8 * math.exp(-0.5 * 4 / (sigma_px**2 + 0.3)), rel=1e-6)
    with pytest.raises(InvalidInput, match="rasterize_mode"):
        render_gaussians(*args, rasterize_mode="mip")
