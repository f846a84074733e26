"""The views' lighting, fitted and divided out: a known light over known albedos, prints and clipped whites."""

from __future__ import annotations

import torch

from pipeline.texture.lighting import (
    Shading, delit_srgb, fit_shading, linear_to_srgb, normal_basis, relit_srgb, srgb_to_linear,
)

LIGHTS = torch.nn.functional.normalize(torch.tensor([[0.35, 0.75, 0.55], [-0.6, 0.3, -0.5]]), dim=-1)


def _two_sided(normals: torch.Tensor) -> torch.Tensor:
    """A light the fit never saw the form of: ambient plus two two-sided directional lights (as the teacher's)."""
    return 0.45 + 0.55 * (normals @ LIGHTS[0]).abs() + 0.25 * (normals @ LIGHTS[1]).abs()


def _sphere(count: int, seed: int) -> torch.Tensor:
    gen = torch.Generator().manual_seed(seed)
    return torch.nn.functional.normalize(torch.randn(count, 3, generator=gen, dtype=torch.float64), dim=-1).float()


def _lit(albedo_srgb: torch.Tensor, normals: torch.Tensor, surface: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Lit sRGB of ``albedo_srgb`` under ``_two_sided`` scaled to median 1 over ``surface``; and that shading."""
    shade = _two_sided(normals) / _two_sided(surface).median()
    return linear_to_srgb(srgb_to_linear(albedo_srgb) * shade[:, None]), shade


def test_a_light_of_degree_four_in_the_normal_is_recovered():
    """Any shading in the basis's span (a quadratic light times a quartic one, unnormalised) comes back to within
    a few thousandths once scaled to median 1, from one flat albedo."""
    normals, surface = _sphere(30_000, 0), _sphere(10_000, 12)
    light = lambda n: (1.0 + 0.3 * n[:, 1] + 0.2 * n[:, 0] * n[:, 2]) * (1.0 + 0.1 * n[:, 2] ** 4)  # noqa: E731
    shade = light(normals) / light(surface).median()
    lit = linear_to_srgb(srgb_to_linear(torch.tensor([[0.3, 0.5, 0.4]])) * shade[:, None])
    assert normal_basis(normals).shape == (len(normals), 35)
    assert (fit_shading(normals, lit, surface).of(normals) - shade).abs().max() < 5e-3  # float32 colours, the ridge


def test_a_solid_colours_shading_is_recovered_to_a_few_percent():
    normals, surface = _sphere(60_000, 1), _sphere(20_000, 2)
    lit, shade = _lit(torch.tensor([[0.2, 0.45, 0.7]]).expand(len(normals), 3), normals, surface)
    fitted = fit_shading(normals, lit, surface).of(normals)
    # |n . l| is no polynomial: a second-degree fit of this light leaves 4.3% (mean absolute), against its 15%
    # spread (mean absolute deviation from 1); the fourth-degree one 2.3%.
    assert (fitted - shade).abs().mean() < 0.03 * shade.mean()
    assert (fitted - shade).abs().mean() < 0.2 * (shade - 1.0).abs().mean()
    assert abs(float(fitted.median()) - float(shade.median())) < 0.02


def test_a_prints_colours_average_out_of_the_fit():
    """Two-colour stripes (dark navy and white), uncorrelated with the normal: the shading is still the light's."""
    normals, surface = _sphere(60_000, 3), _sphere(20_000, 4)
    gen = torch.Generator().manual_seed(5)
    stripe = torch.rand(len(normals), generator=gen) < 0.5
    albedo = torch.where(stripe[:, None], torch.tensor([0.08, 0.1, 0.3]), torch.tensor([0.9, 0.9, 0.88]))
    lit, shade = _lit(albedo, normals, surface)
    fitted = fit_shading(normals, lit, surface).of(normals)
    assert (fitted - shade).abs().mean() < 0.07 * shade.mean()
    delit = delit_srgb(lit, fitted)
    unlit_error = float((lit - albedo).abs().mean())
    assert float((delit - albedo).abs().mean()) < 0.35 * unlit_error  # most of the light is out of the colours


def test_clipped_whites_are_fitted_as_lower_bounds():
    """A white garment: the brightest pixels clip at 1 in the renders; the fit still finds the light's spread."""
    normals, surface = _sphere(60_000, 6), _sphere(20_000, 7)
    lit, shade = _lit(torch.tensor([[0.95, 0.95, 0.95]]).expand(len(normals), 3), normals, surface)
    clipped = (lit >= 0.996).any(-1).float().mean()
    assert clipped > 0.2  # the case this is about
    fitted = fit_shading(normals, lit, surface).of(normals)
    spread_true = float(shade.quantile(0.95) - shade.quantile(0.05))
    spread_fit = float(fitted.quantile(0.95) - fitted.quantile(0.05))
    assert abs(spread_fit - spread_true) < 0.15 * spread_true
    naive = fit_shading(normals, lit.clamp(max=0.99), surface).of(normals)  # clipped pixels taken as they read
    assert spread_fit > float(naive.quantile(0.95) - naive.quantile(0.05)) + 0.1 * spread_true


def test_unlit_views_give_unit_shading_and_relighting_inverts_delighting():
    normals, surface = _sphere(20_000, 8), _sphere(5_000, 9)
    colours = torch.rand(len(normals), 3, generator=torch.Generator().manual_seed(10)) * 0.8 + 0.1
    shading = fit_shading(normals, colours, surface)  # albedo straight: no light to divide out
    assert (shading.of(normals) - 1.0).abs().max() < 0.08
    assert torch.allclose(Shading.unlit().of(normals), torch.ones(len(normals)), atol=1e-5)
    shade = 0.6 + 0.8 * torch.rand(len(normals), generator=torch.Generator().manual_seed(11))
    dark = colours * 0.7  # nothing clips
    assert torch.allclose(delit_srgb(relit_srgb(dark, shade), shade), dark, atol=2e-4)


def test_weighted_pixels_set_the_light():
    """Two sets of pixels of one surface under two lights (as head-on and slanted views disagree): the fit follows
    the set its weights favour, and with equal weights lands between them."""
    normals, surface = _sphere(40_000, 5), _sphere(10_000, 6)
    albedo = torch.tensor([[0.5, 0.5, 0.5]]).expand(len(normals), 3)
    upper = 1.0 + 0.4 * normals[:, 1]
    lower = 1.0 - 0.4 * normals[:, 1]
    half = torch.arange(len(normals)) % 2 == 0
    shade = torch.where(half, upper, lower)
    lit = linear_to_srgb(srgb_to_linear(albedo) * shade[:, None])
    favour_upper = torch.where(half, 1.0, 1e-3)
    fitted = fit_shading(normals, lit, surface, favour_upper).of(surface)
    even = fit_shading(normals, lit, surface).of(surface)
    upper_surface = (1.0 + 0.4 * surface[:, 1]) / (1.0 + 0.4 * surface[:, 1]).median()
    assert (fitted - upper_surface).abs().mean() < 0.01, float((fitted - upper_surface).abs().mean())
    assert (even - 1.0).abs().mean() < 0.02  # the two lights average to none
