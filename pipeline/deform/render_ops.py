"""The renders the deformer's losses read, built from pipeline.render's ops in one place.

Per step the deformer needs, for a batch of views: the antialiased coverage (mask loss, silhouette gradients),
and per-pixel normals and positions (shading, normal and hole losses). Keeping the op chain here means the
stage code never depends on the renderer's call details.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from pipeline.render.antialias import MeshTopology as EdgeTopology
from pipeline.render.antialias import antialias, mesh_topology
from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import Raster, rasterize
from pipeline.render.mesh_views import vertex_normals


@dataclass
class GeometryRender:
    """One batch of views of the current mesh; per-pixel quantities only on the ``P`` covered pixels.

    Attributes:
        raster: the rasterizer's output (face per pixel).
        edges: the antialiasing op's edge adjacency (None: rebuilt per call).
        mask: ``[B, H, W]`` antialiased coverage, differentiable w.r.t. vertex positions at silhouettes.
        fg_index: ``[P]`` flat indices (into ``B*H*W``) of covered pixels.
        fg_view: ``[P]`` view of each covered pixel.
        normals: ``[P, 3]`` unit interpolated vertex normals.
        positions: ``[P, 3]`` interpolated world positions.
        view_dirs: ``[P, 3]`` unit directions camera -> surface.
        cam_centers: ``[P, 3]`` the camera centre of each covered pixel's view.
    """

    raster: Raster
    edges: EdgeTopology | None
    mask: torch.Tensor
    fg_index: torch.Tensor
    fg_view: torch.Tensor
    normals: torch.Tensor
    positions: torch.Tensor
    view_dirs: torch.Tensor
    cam_centers: torch.Tensor

    def to_image(self, values: torch.Tensor) -> torch.Tensor:
        """Scatter per-pixel ``values`` ``[P, ...]`` into ``[B, H, W, ...]`` images (zeros elsewhere)."""
        b, h, w = self.raster.shape
        image = values.new_zeros((b * h * w,) + tuple(values.shape[1:]))
        return image.index_put((self.fg_index,), values).reshape((b, h, w) + tuple(values.shape[1:]))

    def antialiased(self, image: torch.Tensor) -> torch.Tensor:
        """``image`` ``[B, H, W, C]`` of this raster, blended across silhouettes (gradients to vertex positions)."""
        return antialias(image, self.raster, topology=self.edges)


def pixel_rays(cameras: Cameras) -> torch.Tensor:
    """``[B, H, W, 3]`` unit world directions from each camera through its pixel centres."""
    rows = torch.arange(cameras.height, dtype=torch.float32) + 0.5
    cols = torch.arange(cameras.width, dtype=torch.float32) + 0.5
    v, u = torch.meshgrid(rows, cols, indexing="ij")
    x = (u[None] - cameras.cx[:, None, None]) / cameras.fx[:, None, None]
    y = (v[None] - cameras.cy[:, None, None]) / cameras.fy[:, None, None]
    cam_dirs = torch.stack([x, y, torch.ones_like(x)], dim=-1)
    world = torch.einsum("bji,bhwj->bhwi", cameras.rotations.float(), cam_dirs)
    return world / world.norm(dim=-1, keepdim=True)


def interpolate_covered(attr: torch.Tensor, raster: Raster) -> torch.Tensor:
    """Vertex attribute ``[V, C]`` at the covered pixels only: ``[P, C]`` (differentiable, like ``interpolate``)."""
    corners = attr[raster.faces[raster.fg_face]]  # [P, 3, C]
    return (raster.fg_bary.to(attr.dtype)[..., None] * corners).sum(1)


def antialiased_mask(raster: Raster, edges: EdgeTopology | None = None) -> torch.Tensor:
    """``[B, H, W]`` coverage whose silhouette pixels carry gradients w.r.t. vertex positions."""
    coverage = raster.coverage[..., None]
    return antialias(coverage, raster, topology=edges)[..., 0]


def edge_topology(faces: torch.Tensor) -> EdgeTopology:
    """The antialiasing op's edge adjacency of ``faces`` ``[F, 3]``; build once per mesh."""
    return mesh_topology(faces)


def render_geometry(
    verts_world: torch.Tensor,
    faces: torch.Tensor,
    cameras: Cameras,
    need_shading: bool,
    edges: EdgeTopology | None = None,
) -> GeometryRender:
    """Rasterize ``verts_world`` ``[V, 3]`` into ``cameras`` and build the per-pixel quantities the losses use.

    Args:
        verts_world: ``[V, 3]`` metres.
        faces: ``[F, 3]`` int64.
        cameras: ``B`` views.
        need_shading: also interpolate normals and positions (the fine stage); the coarse stage needs masks only.
        edges: ``edge_topology(faces)``, to save rebuilding it per call.
    """
    raster = rasterize(verts_world, faces, cameras=cameras)
    mask = antialiased_mask(raster, edges)
    fg_view = raster.fg_view
    empty = verts_world.new_zeros(0, 3)
    if not need_shading:
        return GeometryRender(raster, edges, mask, raster.fg_index, fg_view, empty, empty, empty, empty)
    normals = interpolate_covered(vertex_normals(verts_world, faces), raster)
    normals = normals / normals.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    positions = interpolate_covered(verts_world, raster)
    cam_centers = cameras.centers.to(positions.dtype)[fg_view]
    view = positions - cam_centers
    view_dirs = view / view.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    return GeometryRender(raster, edges, mask, raster.fg_index, fg_view, normals, positions, view_dirs, cam_centers)
