"""preview.png: the garment on the reference body from a 3/4 front view, shaded, through pipeline.render."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.export.gltf import vertex_normals
from pipeline.parse.colors import linear_to_srgb, srgb_array_to_linear, srgb_to_linear

BACKGROUND_SRGB = (0.95, 0.95, 0.96)
BODY_SRGB = (0.80, 0.76, 0.72)
"""A neutral skin-grey, so the garment's colour is the only strong one in the picture."""
INSIDE_SHADE = 0.6
"""The inside of the garment (seen through its openings) is darker, so it reads as inside."""


@dataclass(frozen=True)
class PreviewView:
    """Where the preview camera stands: a 3/4 front view from slightly above, framing the garment."""

    azimuth_deg: float = 35.0
    elevation_deg: float = 12.0
    fov_deg: float = 30.0
    margin: float = 1.2
    """Frame radius over the garment's bounding-sphere radius: a little body shows around the garment."""
    supersample: int = 2
    """Rendered at this many pixels per output pixel side and box-filtered, for smooth edges."""
    max_render_px: int = 1536
    """Supersampling stops at this rendered side (a 1024 px preview renders at 1x), to bound time and memory."""

    def factor(self, size_px: int) -> int:
        """The supersampling factor used for a ``size_px`` preview."""
        return max(1, min(self.supersample, self.max_render_px // max(size_px, 1)))


@dataclass(frozen=True)
class Preview:
    """A rendered preview.

    Attributes:
        rgb: ``[H, W, 3]`` uint8 sRGB.
        garment_coverage: ``[H, W]`` float in 0..1, the share of each pixel the garment covers.
        body_coverage: ``[H, W]`` float in 0..1, the same for the body.
    """

    rgb: np.ndarray
    garment_coverage: np.ndarray
    body_coverage: np.ndarray


def preview_cameras(garment_vertices: np.ndarray, size_px: int, view: PreviewView):
    """One camera looking at the garment's bounding-sphere centre, far enough to frame it with ``view.margin``."""
    from pipeline.render import orbit_cameras

    lo, hi = garment_vertices.min(axis=0), garment_vertices.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(float(np.linalg.norm(hi - lo)) * 0.5, 1e-3)
    distance = radius * view.margin / np.sin(np.radians(view.fov_deg) * 0.5)
    return orbit_cameras(
        view.elevation_deg, view.azimuth_deg, distance, view.fov_deg, size_px * view.factor(size_px),
        target=tuple(float(c) for c in centre),
        near_m=max(0.01, distance - 4.0 * radius),
        far_m=distance + 4.0 * radius,
    )


def render_preview(
    garment_vertices: np.ndarray,
    garment_faces: np.ndarray,
    garment_srgb: tuple[float, float, float],
    body_vertices: np.ndarray | None = None,
    body_faces: np.ndarray | None = None,
    size_px: int = 512,
    view: PreviewView = PreviewView(),
    garment_uvs: np.ndarray | None = None,
    garment_texture: np.ndarray | None = None,
    roughness: float = 0.85,
    specular: float = 0.04,
) -> Preview:
    """Render the garment (``[V, 3]``, ``[F, 3]``, metres) over the body with Lambert shading and a key light.

    The garment is lit on both sides; its inside is darkened by ``INSIDE_SHADE``. With ``garment_uvs``
    (``[V, 2]``, v up) and ``garment_texture`` (``[H, W, 3]`` uint8 sRGB) its colour is the texture's
    (nearest texel) instead of ``garment_srgb``. ``specular`` (a dielectric's 4% reflectance; 0 turns it off)
    adds a highlight as broad as ``roughness`` makes it, so dark cloth still shows its shape.
    """
    import torch

    from pipeline.render import rasterize

    g_v = np.asarray(garment_vertices, dtype=np.float64)
    g_f = np.asarray(garment_faces, dtype=np.int64)
    parts_v, parts_f, parts_n = [g_v], [g_f], [vertex_normals(g_v, g_f)]
    if body_vertices is not None and body_faces is not None:
        b_v = np.asarray(body_vertices, dtype=np.float64)
        b_f = np.asarray(body_faces, dtype=np.int64)
        parts_v.append(b_v)
        parts_f.append(b_f + len(g_v))
        parts_n.append(vertex_normals(b_v, b_f))
    verts = np.concatenate(parts_v).astype(np.float32)
    faces = np.concatenate(parts_f)
    normals = np.concatenate(parts_n).astype(np.float32)

    cameras = preview_cameras(g_v, size_px, view)
    raster = rasterize(torch.from_numpy(verts), torch.from_numpy(faces), cameras=cameras)
    # Shade only the covered pixels, straight from the raster's barycentrics: most of the frame is background.
    pixel = raster.fg_index.numpy()
    pixel_face = raster.fg_face.numpy()
    bary = raster.fg_bary.detach().numpy().astype(np.float32)[..., None]  # [P, 3, 1]
    corners = faces[pixel_face]
    position = (verts[corners] * bary).sum(axis=1)
    normal = (normals[corners] * bary).sum(axis=1)
    is_garment = pixel_face < len(g_f)
    eye = cameras.centers[0].numpy().astype(np.float32)
    centre = 0.5 * (g_v.min(axis=0) + g_v.max(axis=0))
    light = _key_light(eye, centre)
    shade = _shade(position, normal, eye, light, is_garment)
    highlight = _highlight(position, normal, eye, light, roughness) * specular

    albedo = np.where(is_garment[:, None], srgb_to_linear(garment_srgb), srgb_to_linear(BODY_SRGB))
    if garment_uvs is not None and garment_texture is not None:
        garment_pixels = np.nonzero(is_garment)[0]
        uv = (np.asarray(garment_uvs, dtype=np.float32)[corners[garment_pixels]] * bary[garment_pixels]).sum(axis=1)
        albedo[garment_pixels] = _sample_texture(garment_texture, uv)
    _, height, width = raster.shape
    linear = np.empty((height * width, 3), dtype=np.float32)
    linear[:] = srgb_to_linear(BACKGROUND_SRGB)
    linear[pixel] = albedo * shade[:, None] + np.where(is_garment, highlight, 0.0)[:, None]
    garment_mask = np.zeros(height * width, dtype=np.float32)
    garment_mask[pixel[is_garment]] = 1.0
    body_mask = np.zeros(height * width, dtype=np.float32)
    body_mask[pixel[~is_garment]] = 1.0

    s = view.factor(size_px)
    h, w = height // s, width // s
    # Average in linear light (a box filter on sRGB values would darken edges).
    linear_small = linear.reshape(h, s, w, s, 3).mean(axis=(1, 3))
    rgb = np.round(linear_to_srgb(linear_small) * 255.0).astype(np.uint8)
    garment_cov = garment_mask.reshape(h, s, w, s).mean(axis=(1, 3))
    body_cov = body_mask.reshape(h, s, w, s).mean(axis=(1, 3))
    return Preview(rgb=rgb, garment_coverage=garment_cov, body_coverage=body_cov)


def _sample_texture(image: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Linear colours ``[P, 3]`` of the nearest texels of ``image`` (``[H, W, 3]`` uint8 sRGB) at ``uv`` (v up)."""
    height, width = image.shape[:2]
    col = np.clip((uv[:, 0] * width).astype(np.int64), 0, width - 1)
    row = np.clip(((1.0 - uv[:, 1]) * height).astype(np.int64), 0, height - 1)
    return srgb_array_to_linear(image[row, col, :3] / 255.0)


def _highlight(position: np.ndarray, normal: np.ndarray, eye: np.ndarray, light: np.ndarray,
               roughness: float) -> np.ndarray:
    """Normalised Blinn-Phong lobe ``[P]`` of the key light; exponent from roughness as for GGX (alpha = r^2)."""
    to_eye = eye - position
    to_eye = to_eye / np.maximum(np.linalg.norm(to_eye, axis=1, keepdims=True), 1e-12)
    normal = normal / np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    normal = np.where(np.einsum("pc,pc->p", normal, to_eye)[:, None] < 0.0, -normal, normal)
    half = to_eye + light
    half = half / np.maximum(np.linalg.norm(half, axis=1, keepdims=True), 1e-12)
    alpha = max(float(roughness), 0.05) ** 2
    exponent = max(2.0 / alpha**2 - 2.0, 1.0)
    lit = (normal @ light) > 0.0
    cos_half = np.clip(np.einsum("pc,pc->p", normal, half), 0.0, 1.0)
    return np.where(lit, cos_half**exponent * (exponent + 8.0) / 8.0, 0.0)


def _key_light(eye: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """A unit direction towards a light above and to the left of the camera (a headlight flattens folds)."""
    view_dir = (eye - centre) / np.linalg.norm(eye - centre)
    right = np.cross(np.array([0.0, 1.0, 0.0]), view_dir)
    right /= max(float(np.linalg.norm(right)), 1e-12)
    light = view_dir + np.array([0.0, 0.7, 0.0]) - 0.6 * right
    return (light / np.linalg.norm(light)).astype(np.float32)


def _shade(
    position: np.ndarray, normal: np.ndarray, eye: np.ndarray, light: np.ndarray, is_garment: np.ndarray
) -> np.ndarray:
    """Lambert shade ``[P]`` of surface points ``[P, 3]`` with normals ``[P, 3]``, lit on the side facing the eye."""
    to_eye = eye - position
    normal = normal / np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    facing = np.einsum("pc,pc->p", normal, to_eye)
    normal = np.where(facing[:, None] < 0.0, -normal, normal)  # an open surface is lit on both sides
    shade = 0.3 + 0.7 * np.clip(normal @ light, 0.0, 1.0)
    # The garment's outward normals point away from the body; seen from behind, it is its inside.
    return np.where(is_garment & (facing < 0.0), shade * INSIDE_SHADE, shade)


def write_png(path: Path, rgb: np.ndarray) -> int:
    """Write ``[H, W, 3]`` uint8 as PNG; returns the byte count."""
    from PIL import Image

    Image.fromarray(rgb, mode="RGB").save(path, format="PNG", optimize=True)
    return path.stat().st_size
