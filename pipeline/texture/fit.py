"""Fitting the NeTF to the Gaussian renders through the mesh rasterizer (paper §3.4, the reconstruction loss).

The mesh does not move in this stage, so every training view is rasterized once: each garment pixel becomes a
(surface point, normal, target colour) triple and the fit draws batches of them, an MSE on colour per step. Where
the samples carry the views' shading (``pipeline.texture.lighting``) the field is albedo and is lit by it before
the comparison, so the lit views' shading stays out of the texture.

Pixels are drawn by how squarely their view sees the face under them, against the most head-on view of that face
(``view_weights``): the views show a surface millimetres off the mesh (the relief the mesh lacks, the Gaussians'
own depth), and a pixel cast onto the mesh lands that distance times tan(angle) from its true place, so the
oblique views of a print would smear it over the head-on ones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch

from pipeline.errors import InvalidInput
from pipeline.presets import TextureConfig
from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import rasterize
from pipeline.texture.field import TextureField
from pipeline.texture.lighting import mesh_vertex_normals, pixel_normals, relit_srgb


@dataclass
class PixelSamples:
    """Garment pixels seen by the mesh and the Gaussians alike.

    Attributes:
        points_m: ``[P, 3]`` float32 surface points under the pixel centres.
        rgb: ``[P, 3]`` float32 target colours in [0, 1].
        view: ``[P]`` int64 view each pixel came from.
        normals: ``[P, 3]`` float32 unit normals facing the pixel's camera: the view's own where it has one, else
            the mesh's.
        shade: ``[P]`` float32 grey shading the pixel was lit with, or None (the field is fitted to the colours
            as they are).
        view_cos: ``[P]`` float32 |cos| of the angle between the mesh normal and the direction to the camera, or
            None (every pixel counts alike).
        face: ``[P]`` int64 mesh face under the pixel (with ``view_cos``).
    """

    points_m: torch.Tensor
    rgb: torch.Tensor
    view: torch.Tensor
    normals: torch.Tensor
    shade: torch.Tensor | None = None
    view_cos: torch.Tensor | None = None
    face: torch.Tensor | None = None

    def __len__(self) -> int:
        return int(self.points_m.shape[0])


@torch.no_grad()
def surface_samples(verts_m: torch.Tensor, faces: torch.Tensor, cameras: Cameras, rgb: torch.Tensor,
                    mask: torch.Tensor, view_normals: torch.Tensor | None = None, chunk: int = 8) -> PixelSamples:
    """Rasterize ``verts_m [V, 3]`` into each view; keep pixels the mesh covers where ``mask [B, H, W]`` > 0.5.

    ``rgb [B, H, W, 3]`` are the Gaussian renders the colours are read from; ``view_normals [B, H, W, 3]``
    (optional) their unit normals, which hold relief finer than the mesh; a pixel without one takes the mesh's.
    """
    if rgb.shape[:3] != mask.shape or rgb.shape[0] != len(cameras):
        raise InvalidInput(f"views: rgb {list(rgb.shape)} and mask {list(mask.shape)} do not match "
                           f"{len(cameras)} cameras", field="views.npz")
    points, colours, views, normals, cosines, under = [], [], [], [], [], []
    vertex_normals = mesh_vertex_normals(verts_m, faces)
    for start in range(0, len(cameras), chunk):
        index = list(range(start, min(start + chunk, len(cameras))))
        raster = rasterize(verts_m, faces, cameras=cameras[index])
        tri = raster.faces[raster.fg_face]
        surface = (raster.fg_bary[..., None] * verts_m[tri]).sum(1)
        view_local = raster.fg_view
        pixel = raster.fg_index - view_local * (cameras.height * cameras.width)
        flat_rgb = rgb[index].reshape(len(index), -1, 3)
        flat_mask = mask[index].reshape(len(index), -1)
        keep = flat_mask[view_local, pixel] > 0.5
        facing = pixel_normals(verts_m, vertex_normals, raster, cameras[index],
                               None if view_normals is None else view_normals[index])
        points.append(surface[keep].float())
        colours.append(flat_rgb[view_local, pixel][keep].float())
        views.append(view_local[keep] + start)
        normals.append(facing[keep])
        cosines.append(_view_cos(verts_m, vertex_normals, raster, cameras[index], surface)[keep])
        under.append(raster.fg_face[keep].long())
    return PixelSamples(torch.cat(points), torch.cat(colours), torch.cat(views), torch.cat(normals),
                        view_cos=torch.cat(cosines), face=torch.cat(under))


def _view_cos(verts_m: torch.Tensor, vertex_normals: torch.Tensor, raster, cameras: Cameras,
              surface_m: torch.Tensor) -> torch.Tensor:
    """``[F]`` |cos| between the mesh's interpolated normal and the direction to the camera at ``raster``'s
    covered pixels (the mesh's own normal: the views' carry relief, and the parallax is the mesh's)."""
    from pipeline.render.mesh_raster import interpolate

    n = interpolate(vertex_normals, raster).reshape(-1, 3)[raster.fg_index]
    to_camera = cameras.centers[raster.fg_view] - surface_m
    return torch.nn.functional.cosine_similarity(n, to_camera, dim=-1, eps=1e-8).abs().float()


MIN_VIEW_COS = 1e-3
"""Floor of a pixel's cos (a view along the surface still counts a little where no other sees that face)."""


def view_weights(samples: PixelSamples, power: float) -> torch.Tensor | None:
    """``[P]`` float64 draw weights ``(cos / best cos of the same face) ** power``, or None (every pixel alike)
    where ``power`` is 0 or the samples carry no angles. Relative to the face's best view, so a face that only
    oblique views see is still fitted to them as fully as any other face to its head-on views."""
    if power <= 0 or samples.view_cos is None or samples.face is None or len(samples) == 0:
        return None
    cos = samples.view_cos.double().clamp_min(MIN_VIEW_COS)
    best = torch.zeros(int(samples.face.max()) + 1, dtype=torch.float64).scatter_reduce(
        0, samples.face, cos, "amax", include_self=False)
    return (cos / best[samples.face]) ** power


def predicted_rgb(field: TextureField, samples: PixelSamples, pick: torch.Tensor) -> torch.Tensor:
    """``[K, 3]`` the colours the field predicts for samples ``pick [K]``: lit by their shading when they carry
    one (the field then holds albedo), else the field as it is."""
    colour = field(samples.points_m[pick])
    if samples.shade is None:
        return colour
    return relit_srgb(colour, samples.shade[pick])


@dataclass
class FitLog:
    losses: list[float]
    seconds_per_step: float


def fit_field(field: TextureField, samples: PixelSamples, config: TextureConfig, seed: int = 0,
              on_step: Callable[[int], None] | None = None) -> FitLog:
    """Adam on MSE(field(points), rgb) over random pixel batches, hash table and MLP at their own rates."""
    import time

    if len(samples) == 0:
        raise InvalidInput("views.npz: no garment pixel of the views falls on the mesh", field="views.npz")
    optimizer = torch.optim.Adam([
        {"params": field.hash_parameters(), "lr": config.lr_hash},
        {"params": field.mlp.parameters(), "lr": config.lr_mlp},
    ], betas=(0.9, 0.99), eps=1e-15, fused=True)
    gen = torch.Generator().manual_seed(int(seed))
    batch = min(config.pixels_per_step, len(samples))
    weights = view_weights(samples, config.view_weight_power)
    # drawn by inverting the weights' running sum: torch.multinomial caps categories at 2^24 and redoes its setup
    # every call; this is one searchsorted a step
    cdf = None if weights is None else torch.cumsum(weights, 0) / weights.sum()
    losses: list[float] = []
    started = time.perf_counter()
    for step in range(config.iterations):
        if cdf is None:
            pick = torch.randint(0, len(samples), (batch,), generator=gen)
        else:
            draws = torch.rand(batch, generator=gen, dtype=torch.float64)
            pick = torch.searchsorted(cdf, draws).clamp_max(len(samples) - 1)
        loss = torch.nn.functional.mse_loss(predicted_rgb(field, samples, pick), samples.rgb[pick])
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        losses.append(float(loss.detach()))
        if on_step is not None:
            on_step(step)
    seconds = (time.perf_counter() - started) / max(config.iterations, 1)
    return FitLog(losses, seconds)


def render_field(field: TextureField, verts_m: torch.Tensor, faces: torch.Tensor, cameras: Cameras,
                 background: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> torch.Tensor:
    """``[B, H, W, 3]`` the field's colours on the mesh over ``background``, differentiable w.r.t. the field."""
    raster = rasterize(verts_m, faces, cameras=cameras)
    with torch.no_grad():
        tri = raster.faces[raster.fg_face]
        surface = (raster.fg_bary[..., None] * verts_m[tri]).sum(1)
    b, h, w = raster.shape
    image = torch.tensor(background, dtype=torch.float32).repeat(b * h * w, 1)
    image = image.index_put((raster.fg_index,), field(surface))
    return image.reshape(b, h, w, 3)
