"""Differentiable rendering core: cameras, a mesh rasterizer and a Gaussian splatter (CPU kernels, GPU drop-ins).

Conventions (every stage relies on these):

- World: metres, Y up, the garment's front facing +Z (glTF 2.0).
- Camera space: OpenCV, x right, y down, z forward; a visible point has positive camera z, its depth in metres.
  ``Cameras.world_to_cam`` is ``[B, 4, 4]``; intrinsics ``fx, fy, cx, cy`` in pixels.
- Images: ``[B, H, W, C]`` (or ``[B, H, W]``), row 0 at the top. Pixel ``(i, j)`` has its centre at image
  coordinates ``(j + 0.5, i + 0.5)``; ``u = fx x / z + cx``.
- Clip space (``Cameras.full_proj``, ``Cameras.to_clip``): ``[B, V, 4]`` with ``w`` = camera z, NDC in [-1, 1],
  NDC y = -1 at row 0, NDC z = -1 at the near plane. This is the clip space nvdiffrast rasterizes.
- Orbit rigs: azimuth 0 looks at the garment's front from +Z, azimuth 90 from +X; positive elevation looks down.
- Gaussians: ``quats`` are ``[N, 4]`` w-x-y-z (not necessarily normalised), ``scales`` linear metres,
  ``opacities`` in [0, 1]; the PLY file stores logit opacity and log scales (the 3DGS layout).

Mesh ops chain as in nvdiffrast: ``rasterize`` -> ``interpolate`` -> ``antialias``. A training step rasterizes
once and passes the ``Raster`` (and a ``mesh_topology(faces)`` built once per mesh) to ``render_mask``,
``render_positions``, ``render_normals`` and ``view_dot_normal``. Two-sided; triangles with a vertex behind the
near plane are dropped (no clipping). Gaussians: ``render_gaussians`` (numba tile compositor, hand-written
backward) with ``render_gaussians_reference`` as its pure-torch twin; ``read_splat_ply`` / ``write_splat_ply``, and
``read_spz`` / ``write_spz`` for Niantic's compressed ``.spz``.

``rasterize`` and ``render_gaussians`` take ``backend=None`` ("cpu", or "cuda" = nvdiffrast / gsplat, chosen by
the tensors' device when None, see ``backends``); ``interpolate`` and ``antialias`` follow their ``Raster``.

Processes that import torch before this package should set ``OMP_WAIT_POLICY=PASSIVE`` in their environment:
otherwise the numba kernels run single-threaded, and torch's own ops slow down badly on a loaded machine
(see ``_threads``).
"""

from pipeline.render._threads import prefer_passive_openmp

prefer_passive_openmp()  # before torch loads: see pipeline.render._threads

from pipeline.render.antialias import MeshTopology, antialias, mesh_topology  # noqa: E402
from pipeline.render.cameras import (  # noqa: E402
    Cameras,
    eval_ring,
    look_at,
    orbit_cameras,
    paper_views,
    random_views,
)
from pipeline.render.gaussian_project import project_gaussians, rgb_to_sh_dc, sh_to_rgb  # noqa: E402
from pipeline.render.gaussians import render_gaussians, render_gaussians_reference  # noqa: E402
from pipeline.render.mesh_raster import Raster, interpolate, rasterize  # noqa: E402
from pipeline.render.mesh_views import (  # noqa: E402
    face_normals,
    render_mask,
    render_normals,
    render_positions,
    vertex_normals,
    view_dot_normal,
)
from pipeline.render.splat_ply import SplatCloud, read_splat_ply, write_splat_ply  # noqa: E402
from pipeline.render.spz import read_spz, write_spz  # noqa: E402

__all__ = [
    "Cameras",
    "MeshTopology",
    "Raster",
    "SplatCloud",
    "antialias",
    "eval_ring",
    "face_normals",
    "interpolate",
    "look_at",
    "mesh_topology",
    "orbit_cameras",
    "paper_views",
    "project_gaussians",
    "random_views",
    "rasterize",
    "read_splat_ply",
    "read_spz",
    "render_gaussians",
    "render_gaussians_reference",
    "render_mask",
    "render_normals",
    "render_positions",
    "rgb_to_sh_dc",
    "sh_to_rgb",
    "vertex_normals",
    "view_dot_normal",
    "write_splat_ply",
    "write_spz",
]
