"""The views' lighting, so that the texture can hold albedo and not radiance (paper §3.4 fits the NeTF to lit
renders; glTF's ``baseColorTexture`` is albedo, which an engine lights again).

A lit view's pixel is, in linear light, the surface's albedo times the shading at its normal. Here the shading is
a grey polynomial of the unit normal of degree 4 (the span of the spherical harmonics up to degree 4, 25 functions
on the sphere: second order alone leaves two-sided light such as ``|n . l|`` 4% off, mean absolute, and on the
sewn white tee's teacher views the texture 4.7 dB further from the true albedo than degree 4 did), fitted by least
squares to the training pixels' linear luminance as if the garment had one flat albedo: a print's colours do not
follow the normal over a whole garment, so they average out of the fit and the shading's dependence on the normal
is left.
Pixels clipped at white carry only a lower bound and are fitted as censored values. The shading is scaled so its
median over the garment's surface is 1: the texture keeps the views' median brightness (the colour the prompt
named) and loses only the variation with the normal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

LIGHT_DEGREE = 4
"""Degree of the shading polynomial in the normal's coordinates."""
EXPONENTS = tuple((a, b, c) for a in range(LIGHT_DEGREE + 1) for b in range(LIGHT_DEGREE + 1 - a)
                  for c in range(LIGHT_DEGREE + 1 - a - b))
"""``x^a y^b z^c`` with ``a + b + c <= LIGHT_DEGREE``: 35 monomials, which on the unit sphere span the 25 spherical
harmonics of degree <= 4 (x² + y² + z² = 1 makes some combinations equal: the ridge picks the smallest)."""
MIN_SHADE = 0.05
"""Floor of the fitted shading (a clipped-dark pixel must not make the albedo infinite)."""
WHITE_CLIP = 0.996
"""A channel at or above this (sRGB) was clipped by the renderer: its true value is at least this."""
CENSORED_ROUNDS = 4
"""Least-squares rounds in which clipped pixels take max(observed, predicted)."""
RIDGE = 1e-6
"""Relative ridge on the normal equations (a view set that never sees some normal directions stays solvable)."""
LUMA = (0.2126, 0.7152, 0.0722)
"""Rec. 709 weights of linear RGB in luminance."""


def srgb_to_linear(srgb: torch.Tensor) -> torch.Tensor:
    """The sRGB transfer curve undone (IEC 61966-2-1), differentiable; values in [0, 1]."""
    c = srgb.clamp(0.0, 1.0)
    return torch.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055).clamp_min(1e-8) ** 2.4)


def linear_to_srgb(linear: torch.Tensor) -> torch.Tensor:
    """The sRGB transfer curve on linear values, clipped to [0, 1] first as a renderer's output is; differentiable
    (the clip passes no gradient where a value is beyond white)."""
    c = linear.clamp(0.0, 1.0)
    return torch.where(c <= 0.0031308, c * 12.92, 1.055 * c.clamp_min(1e-8) ** (1.0 / 2.4) - 0.055)


def normal_basis(normals: torch.Tensor) -> torch.Tensor:
    """``[N, len(EXPONENTS)]`` float64 monomials ``x^a y^b z^c`` of unit ``normals [N, 3]``; the first is 1."""
    n = normals.double()
    powers = [torch.stack([n[:, axis] ** k for k in range(LIGHT_DEGREE + 1)], dim=-1) for axis in range(3)]
    return torch.stack([powers[0][:, a] * powers[1][:, b] * powers[2][:, c] for a, b, c in EXPONENTS], dim=-1)


@dataclass(frozen=True)
class Shading:
    """Grey shading as a function of the unit normal: ``max(normal_basis(n) . coefficients, MIN_SHADE)``."""

    coefficients: tuple[float, ...]

    @classmethod
    def unlit(cls) -> "Shading":
        """Shading 1 at every normal: the views are taken as albedo (nothing is divided out)."""
        return cls((1.0,) + (0.0,) * (len(EXPONENTS) - 1))

    def of(self, normals: torch.Tensor) -> torch.Tensor:
        """``[N]`` float32 shading at unit ``normals [N, 3]``."""
        c = torch.tensor(self.coefficients, dtype=torch.float64)
        return (normal_basis(normals) @ c).clamp_min(MIN_SHADE).float()

    def spread(self, normals: torch.Tensor) -> dict[str, float]:
        """The 5th and 95th percentiles of the shading over ``normals [N, 3]`` (how much light was divided out)."""
        shade = self.of(normals).double().numpy()
        return {"shade_p5": round(float(np.percentile(shade, 5)), 4),
                "shade_p95": round(float(np.percentile(shade, 95)), 4)}


def luminance(linear_rgb: torch.Tensor) -> torch.Tensor:
    """``[N]`` linear luminance of ``[N, 3]`` linear RGB."""
    return linear_rgb.double() @ torch.tensor(LUMA, dtype=torch.float64)


def fit_shading(normals: torch.Tensor, srgb: torch.Tensor, surface_normals: torch.Tensor,
                weights: torch.Tensor | None = None) -> Shading:
    """The shading of lit pixels: unit ``normals [P, 3]`` (facing the camera) and their colours ``srgb [P, 3]``;
    scaled so its median over ``surface_normals [V, 3]`` (the garment's own, one per vertex) is 1. ``weights [P]``:
    each pixel's share in the least squares (the texture fit's draw weights, so the light is fitted on the pixels
    that set the albedo), or None: all alike."""
    basis = normal_basis(normals)
    target = luminance(srgb_to_linear(srgb.float()))
    clipped = (srgb >= WHITE_CLIP).any(dim=-1)
    weighted = basis if weights is None else basis * (weights.double() / weights.double().mean())[:, None]
    gram = weighted.T @ basis
    size = len(EXPONENTS)
    gram = gram + RIDGE * torch.trace(gram) / size * torch.eye(size, dtype=torch.float64)
    observed = target.clone()
    coefficients = torch.linalg.solve(gram, weighted.T @ observed)
    for _ in range(CENSORED_ROUNDS if bool(clipped.any()) else 0):
        # A clipped pixel was at least as bright as it reads: take the fit's value where that is brighter.
        observed = torch.where(clipped, torch.maximum(target, basis @ coefficients), target)
        coefficients = torch.linalg.solve(gram, weighted.T @ observed)
    median = float(torch.median((normal_basis(surface_normals) @ coefficients).clamp_min(1e-9)))
    if not np.isfinite(median) or median <= 1e-6:  # views darker than any light explains: leave them as they are
        return Shading.unlit()
    return Shading(tuple(float(c) for c in (coefficients / median)))


def relit_srgb(albedo_srgb: torch.Tensor, shade: torch.Tensor) -> torch.Tensor:
    """``[..., 3]`` sRGB albedo lit by grey ``shade [...]``, clipped at white as the views were rendered."""
    return linear_to_srgb(srgb_to_linear(albedo_srgb) * shade[..., None])


def delit_srgb(lit_srgb: torch.Tensor, shade: torch.Tensor) -> torch.Tensor:
    """``[..., 3]`` sRGB of lit colours with grey ``shade [...]`` divided out (clipped to [0, 1])."""
    return linear_to_srgb(srgb_to_linear(lit_srgb) / shade[..., None])


def mesh_vertex_normals(verts_m: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """``[V, 3]`` float32 area-weighted unit vertex normals of the mesh."""
    from pipeline.geometry.normals import vertex_normals

    return torch.as_tensor(vertex_normals(verts_m.double().numpy(), faces.numpy()), dtype=torch.float32)


def pixel_normals(verts_m: torch.Tensor, vertex_normals_: torch.Tensor, raster, cameras,
                  view_normals: torch.Tensor | None = None) -> torch.Tensor:
    """``[P, 3]`` unit normals at ``raster``'s covered pixels (its ``fg_index`` order), each facing its camera:
    the view's own normal (``view_normals [B, H, W, 3]``, zero where it has none) where there is one, else the
    mesh's (``vertex_normals_ [V, 3]`` interpolated) turned towards the camera, so a sheet seen from inside
    (through an opening) is lit on the side it shows."""
    from pipeline.render.mesh_raster import interpolate

    n = interpolate(vertex_normals_, raster).reshape(-1, 3)[raster.fg_index]
    n = torch.nn.functional.normalize(n, dim=-1, eps=1e-8)
    tri = raster.faces[raster.fg_face]
    to_camera = cameras.centers[raster.fg_view] - (raster.fg_bary[..., None] * verts_m[tri]).sum(1)
    n = torch.where(((n * to_camera).sum(-1) < 0)[:, None], -n, n)
    if view_normals is None:
        return n
    seen = view_normals.reshape(-1, 3)[raster.fg_index].float()
    has = (seen.norm(dim=-1) > 0.5)[:, None]
    return torch.where(has, torch.nn.functional.normalize(seen, dim=-1, eps=1e-8), n)


@torch.no_grad()
def shade_images(verts_m: torch.Tensor, faces: torch.Tensor, cameras, shading: Shading,
                 view_normals: torch.Tensor | None = None) -> torch.Tensor:
    """``[B, H, W]`` the shading of the mesh seen from ``cameras`` (1 off it), at the normals ``pixel_normals``
    picks (``view_normals [B, H, W, 3]`` where given)."""
    from pipeline.render.mesh_raster import rasterize

    raster = rasterize(verts_m, faces, cameras=cameras)
    normals = pixel_normals(verts_m, mesh_vertex_normals(verts_m, faces), raster, cameras, view_normals)
    b, h, w = raster.shape
    shade = torch.ones(b * h * w)
    shade[raster.fg_index] = shading.of(normals)
    return shade.reshape(b, h, w)
