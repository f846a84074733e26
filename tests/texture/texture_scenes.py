"""A small open garment-like tube and views of a known colour field on it, built here (no other stage runs).

A uniquely named module (not conftest) so tests can import it under pytest's default import mode."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
import trimesh

from pipeline.deform.guidance import Guidance, write_views
from pipeline.render.cameras import Cameras, orbit_cameras
from pipeline.render.mesh_raster import interpolate, rasterize


def open_tube(radius_m=0.2, height_m=0.6, rings=16, segments=40, y0_m=-0.3):
    """An open cylinder around Y with a flared lower half: vertices ``[V, 3]``, faces ``[F, 3]``, its two rims."""
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    heights = np.linspace(y0_m, y0_m + height_m, rings)
    rows = []
    for y in heights:
        r = radius_m * (1.0 + 0.4 * max(0.0, -y) / height_m)
        rows += [[r * np.sin(a), y, r * np.cos(a)] for a in angles]
    vertices = np.array(rows)
    faces = []
    for ring in range(rings - 1):
        for s in range(segments):
            a, b = ring * segments + s, ring * segments + (s + 1) % segments
            faces += [[a, b, b + segments], [a, b + segments, a + segments]]
    rims = {"hem": np.arange(segments), "waist": np.arange(segments) + (rings - 1) * segments}
    return vertices, np.array(faces, dtype=np.int64), rims


def stripe_colour(points_m: np.ndarray | torch.Tensor) -> torch.Tensor:
    """A smooth colour field: soft horizontal stripes (5 cm) and a colour drift around the tube."""
    p = torch.as_tensor(points_m, dtype=torch.float32)
    stripes = 0.5 + 0.5 * torch.sin(p[:, 1] * (2 * np.pi / 0.1))
    drift = 0.5 + 0.5 * torch.sin(torch.atan2(p[:, 0], p[:, 2]))
    return torch.stack([0.2 + 0.7 * stripes, 0.15 + 0.6 * drift, 0.8 - 0.5 * stripes * drift], dim=-1)


def print_colour(points_m: np.ndarray | torch.Tensor) -> torch.Tensor:
    """A print that does not follow the normal: soft 6 cm horizontal stripes crossed by nine soft stripes round the
    tube (finer than any second-order function of the normal), two colours blended."""
    p = torch.as_tensor(points_m, dtype=torch.float32)
    rows = 0.5 + 0.5 * torch.sin(p[:, 1] * (2 * np.pi / 0.06))
    columns = 0.5 + 0.5 * torch.sin(9.0 * torch.atan2(p[:, 0], p[:, 2]))
    weight = (0.5 * rows + 0.5 * columns)[:, None]
    return torch.tensor([0.75, 0.2, 0.15]) * weight + torch.tensor([0.15, 0.3, 0.6]) * (1.0 - weight)


def ring_cameras(n_views: int, size_px: int, azimuth_offset_deg: float = 0.0, elevations=(-30.0, 0.0, 30.0)
                 ) -> Cameras:
    per_row = -(-n_views // len(elevations))
    elev = np.repeat(np.asarray(elevations), per_row)[:n_views]
    azim = (np.tile(np.arange(per_row) * 360.0 / per_row, len(elevations))[:n_views] + azimuth_offset_deg)
    return orbit_cameras(elev, azim, 1.6, 40.0, size_px)


@torch.no_grad()
def field_views(vertices_m: np.ndarray, faces: np.ndarray, cameras: Cameras, colour=stripe_colour
                ) -> tuple[torch.Tensor, torch.Tensor]:
    """Views of ``colour`` (``stripe_colour``) on the mesh over white: rgb ``[B, H, W, 3]`` and mask ``[B, H, W]``."""
    verts = torch.as_tensor(vertices_m, dtype=torch.float32)
    raster = rasterize(verts, torch.as_tensor(faces), cameras=cameras)
    tri = raster.faces[raster.fg_face]
    surface = (raster.fg_bary[..., None] * verts[tri]).sum(1)
    b, h, w = raster.shape
    rgb = torch.ones(b * h * w, 3)
    rgb[raster.fg_index] = colour(surface)
    return rgb.reshape(b, h, w, 3), raster.coverage


@torch.no_grad()
def mesh_normal_views(vertices_m: np.ndarray, faces: np.ndarray, cameras: Cameras) -> torch.Tensor:
    """``[B, H, W, 3]`` the mesh's own interpolated unit normals, turned to face each camera (zero off it)."""
    from pipeline.geometry.normals import vertex_normals

    verts = torch.as_tensor(vertices_m, dtype=torch.float32)
    raster = rasterize(verts, torch.as_tensor(faces), cameras=cameras)
    n = interpolate(torch.as_tensor(vertex_normals(vertices_m, faces), dtype=torch.float32), raster)
    n = torch.nn.functional.normalize(n.reshape(-1, 3)[raster.fg_index], dim=-1)
    to_cam = cameras.centers[raster.fg_view] - (raster.fg_bary[..., None] * verts[raster.faces[raster.fg_face]]).sum(1)
    n = torch.where(((n * to_cam).sum(-1) < 0)[:, None], -n, n)
    b, h, w = raster.shape
    out = torch.zeros(b * h * w, 3)
    out[raster.fg_index] = n
    return out.reshape(b, h, w, 3)


LIGHT_DIRS = torch.nn.functional.normalize(torch.tensor([[0.5, 0.8, 0.3], [-0.7, 0.2, -0.6]]), dim=-1)


def studio_shade(normals: torch.Tensor) -> torch.Tensor:
    """``[...]`` a grey two-sided light at unit ``normals [..., 3]``: ambient plus two directional lights (the
    embedded teacher's form, other directions), 0.6-1.3 over the tube (median about 1)."""
    return 1.25 * (0.4 + 0.6 * (normals @ LIGHT_DIRS[0]).abs() + 0.3 * (normals @ LIGHT_DIRS[1]).abs())


def lit_views(rgb: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
    """``rgb [B, H, W, 3]`` (albedo, sRGB) lit by ``studio_shade`` at ``normals [B, H, W, 3]``, in sRGB clipped at
    white; background (zero normal) left as it is."""
    from pipeline.texture.lighting import relit_srgb

    on = normals.norm(dim=-1) > 0.5
    shade = torch.where(on, studio_shade(normals), torch.ones_like(on, dtype=torch.float32))
    return relit_srgb(rgb, shade)


def write_stage_inputs(folder: Path, size_px: int = 96, n_views: int = 24, lit: bool = False) -> None:
    """A texture stage's inputs in ``folder``: the tube as fine.ply (+ openings) and its views as views.npz
    (normal maps: the tube's own normals, so the baked normal map should come out flat): ``stripe_colour``
    straight, or with ``lit`` ``print_colour`` lit by ``studio_shade`` (``stripe_colour`` drifts round the tube,
    i.e. with the normal, as no garment's colour does)."""
    vertices, faces, rims = open_tube()
    trimesh.Trimesh(vertices, faces, process=False).export(folder / "fine.ply")
    (folder / "fine.openings.json").write_text(json.dumps(
        {"category": "skirt", "openings": [{"label": k, "loop": [int(i) for i in v]} for k, v in rims.items()]}))
    cams = ring_cameras(n_views, size_px)
    rgb, mask = field_views(vertices, faces, cams, print_colour if lit else stripe_colour)
    normals = mesh_normal_views(vertices, faces, cams)
    write_views(folder / "views.npz", Guidance(cams, lit_views(rgb, normals) if lit else rgb, mask, normals))
