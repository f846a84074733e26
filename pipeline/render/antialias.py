"""Analytic silhouette antialiasing (after nvdiffrast, Laine et al. 2020, "Modular primitives", sec. 3.3).

Where a silhouette edge of the nearer triangle passes between two neighbouring pixel centres, the two colours
are blended by how far past the midpoint the edge lies. The blend weight is a differentiable function of the
edge's projected end points, which is what gives a mask (or any image) gradients with respect to vertex
positions. The pair search runs in numba; the blend runs in torch.

Limits (as nvdiffrast's): only silhouette edges near the triangle at a covered pixel centre are found (within
two vertex rings, three against background), so meshes whose triangles are much smaller than a pixel lose some
edge coverage; measured on a sphere at 64^2, coverage error was 0.1 px total at ~2.7 px triangles and grew
again at ~1.3 px triangles. Open meshes work: their boundary edges are always silhouettes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pipeline.errors import InvalidInput
from pipeline.render import _silhouette
from pipeline.render._threads import run_chunks
from pipeline.render.mesh_raster import Raster


@dataclass(frozen=True)
class MeshTopology:
    """Edge adjacency of a triangle mesh; build once per mesh with ``mesh_topology`` and reuse across renders.

    Attributes:
        edges: ``[E, 2]`` int32 vertex ids of each undirected edge.
        edge_faces: ``[E, 2]`` int64 the faces on each side; ``-1`` in column 1 for boundary edges. Edges shared
            by more than two faces are treated as boundaries (always silhouettes).
        face_edges: ``[F, 3]`` int32 edge id of each face's edge from corner k to corner k+1.
        vertex_edge_start, vertex_edges: ``[V + 1]`` / ``[2E]`` int64 CSR lists of the edges at each vertex.
    """

    edges: np.ndarray
    edge_faces: np.ndarray
    face_edges: np.ndarray
    vertex_edge_start: np.ndarray
    vertex_edges: np.ndarray


def mesh_topology(faces: torch.Tensor | np.ndarray) -> MeshTopology:
    """Edge adjacency of ``faces [F, 3]``."""
    tri = np.asarray(faces.detach().cpu() if isinstance(faces, torch.Tensor) else faces, dtype=np.int64)
    corner_pairs = np.stack([tri, np.roll(tri, -1, axis=1)], axis=-1).reshape(-1, 2)  # [3F, 2], corner k -> k+1
    undirected = np.sort(corner_pairs, axis=1)
    edges, edge_of_corner = np.unique(undirected, axis=0, return_inverse=True)
    edge_of_corner = edge_of_corner.reshape(-1)
    face_of_corner = np.repeat(np.arange(len(tri)), 3)
    order = np.argsort(edge_of_corner, kind="stable")
    sorted_edges = edge_of_corner[order]
    first = np.searchsorted(sorted_edges, np.arange(len(edges)), side="left")
    count = np.searchsorted(sorted_edges, np.arange(len(edges)), side="right") - first
    edge_faces = np.full((len(edges), 2), -1, dtype=np.int64)
    edge_faces[:, 0] = face_of_corner[order[first]]
    manifold = count == 2
    edge_faces[manifold, 1] = face_of_corner[order[first[manifold] + 1]]
    n_verts = int(tri.max()) + 1 if tri.size else 0
    ends = edges.reshape(-1)
    by_vertex = np.argsort(ends, kind="stable")
    vertex_edge_start = np.zeros(n_verts + 1, dtype=np.int64)
    np.cumsum(np.bincount(ends, minlength=n_verts), out=vertex_edge_start[1:])
    return MeshTopology(
        edges=edges.astype(np.int32),
        edge_faces=edge_faces,
        face_edges=edge_of_corner.reshape(-1, 3).astype(np.int32),
        vertex_edge_start=vertex_edge_start,
        vertex_edges=(by_vertex // 2).astype(np.int64),
    )


def _screen_positions(verts_clip: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """``[B, V, 2]`` pixel positions of clip-space vertices (differentiable)."""
    w = verts_clip[..., 3:4]
    safe_w = torch.where(w.abs() > 1e-8, w, torch.ones_like(w))
    ndc = verts_clip[..., :2] / safe_w
    scale = torch.tensor([0.5 * width, 0.5 * height], dtype=verts_clip.dtype, device=verts_clip.device)
    return (ndc + 1.0) * scale


def _silhouettes(screen_xy: torch.Tensor, faces_np: np.ndarray, topology: MeshTopology
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per view (numba): silhouette edges ``[B, E]``, their end vertices ``[B, V]``, and the faces within two
    vertex rings of one ``[B, F]``."""
    xy = screen_xy.detach().double().cpu().contiguous().numpy()
    n_views = xy.shape[0]
    is_silhouette = np.empty((n_views, len(topology.edges)), dtype=bool)
    on_silhouette = np.empty((n_views, len(topology.vertex_edge_start) - 1), dtype=bool)
    near = np.empty((n_views, len(topology.face_edges)), dtype=bool)
    run_chunks(lambda start, stop: _silhouette.silhouettes(
        xy, faces_np, topology.edges, topology.edge_faces, topology.vertex_edge_start, topology.vertex_edges,
        is_silhouette, on_silhouette, near, start, stop), n_views)
    return is_silhouette, on_silhouette, near


def _find_pairs(raster: Raster, screen: torch.Tensor, faces: torch.Tensor, topology: MeshTopology) -> np.ndarray:
    """``[K, 5]`` int64 rows ``(view, front pixel, other pixel, edge, horizontal)`` for the blend."""
    b, h, w = raster.shape
    faces_np = faces.to(torch.int32).cpu().numpy()
    is_silhouette, on_silhouette, near = _silhouettes(screen, faces_np, topology)
    face_id = raster.face_id.to(torch.int32).cpu().numpy()
    depth = raster.depth.detach().float().cpu().numpy()
    screen_np = screen.float().cpu().numpy()
    found = np.empty((b, 2 * h * w, 4), dtype=np.int64)
    counts = np.zeros(b, dtype=np.int64)
    run_chunks(lambda start, stop: _silhouette.find_silhouette_pairs(
        face_id, depth, screen_np, faces_np, topology.edges, topology.vertex_edge_start, topology.vertex_edges,
        is_silhouette, on_silhouette, near, found, counts, start, stop), b)
    rows = [np.concatenate([np.full((counts[v], 1), v, dtype=np.int64), found[v, :counts[v]]], axis=1)
            for v in range(b)]
    return np.concatenate(rows, axis=0)


def antialias(
    color: torch.Tensor,
    raster: Raster,
    verts_clip: torch.Tensor | None = None,
    faces: torch.Tensor | None = None,
    *,
    topology: MeshTopology | None = None,
) -> torch.Tensor:
    """Blend colours across silhouette edges so the image is differentiable w.r.t. vertex positions.

    Args:
        color: ``[B, H, W, C]`` shaded image made from ``raster`` (e.g. by ``interpolate``).
        raster: the ``Raster`` it was made from; ``verts_clip`` and ``faces`` default to the raster's.
        topology: ``mesh_topology(faces)``, built here when omitted (pass it to save that work per call).
    Returns:
        ``[B, H, W, C]`` antialiased image.
    """
    b, h, w = raster.shape
    if color.ndim != 4 or tuple(color.shape[:3]) != (b, h, w):
        raise InvalidInput(f"color: expected [{b}, {h}, {w}, C], got {list(color.shape)}", field="color")
    verts_clip = raster.verts_clip if verts_clip is None else verts_clip
    faces = raster.faces if faces is None else faces.long()
    if raster.native is not None:
        from pipeline.render import _cuda

        return _cuda.antialias(color, raster, topology_hash=None)
    topology = mesh_topology(faces) if topology is None else topology
    if topology.face_edges.shape[0] != faces.shape[0]:
        raise InvalidInput(f"topology: built for {topology.face_edges.shape[0]} faces, mesh has {faces.shape[0]}",
                           field="topology")
    screen = _screen_positions(verts_clip, h, w)
    # The pairs depend only on the raster's geometry: a step that antialiases several images of one raster
    # (mask, shading, normals) searches once.
    own_geometry = verts_clip is raster.verts_clip and faces is raster.faces
    cached = raster.silhouette_pairs.get(id(topology)) if own_geometry else None
    if cached is not None and cached[0] is topology:
        pairs = cached[1]
    else:
        with torch.no_grad():
            pairs = _find_pairs(raster, screen.detach(), faces, topology)
        if own_geometry:
            raster.silhouette_pairs[id(topology)] = (topology, pairs)
    flat = color.reshape(b * h * w, -1)
    if len(pairs) == 0:
        return color
    pairs_t = torch.from_numpy(pairs).to(color.device)
    view, front, other, edge, horizontal = pairs_t.unbind(1)
    horizontal = horizontal.bool()
    edge_verts = torch.from_numpy(topology.edges).to(color.device).long()[edge]  # [K, 2]
    a = screen[view, edge_verts[:, 0]]
    e = screen[view, edge_verts[:, 1]]
    # Pixel centres and the crossing, written for the horizontal case with (x, y) swapped for vertical pairs.
    along = torch.where(horizontal, 0, 1)
    across = 1 - along
    pix_front = front - view * (h * w)
    pix_other = other - view * (h * w)
    front_centre = torch.stack([pix_front % w, torch.div(pix_front, w, rounding_mode="floor")], -1).to(a.dtype) + 0.5
    other_centre = torch.stack([pix_other % w, torch.div(pix_other, w, rounding_mode="floor")], -1).to(a.dtype) + 0.5

    def pick(t: torch.Tensor, axis: torch.Tensor) -> torch.Tensor:
        return t.gather(1, axis[:, None]).squeeze(1)

    a_along, a_across = pick(a, along), pick(a, across)
    e_along, e_across = pick(e, along), pick(e, across)
    s = (pick(front_centre, across) - a_across) / (e_across - a_across)
    crossing = a_along + s * (e_along - a_along)
    step = pick(other_centre, along) - pick(front_centre, along)  # +1 or -1
    t = (crossing - pick(front_centre, along)) * step  # 0 at the front centre, 1 at the other
    c_front, c_other = flat[front], flat[other]
    # The front triangle covers [.., t] along the pair: past the midpoint it spills into the other pixel,
    # short of it the other side shows through in the front pixel.
    spill = (t - 0.5).clamp(min=0.0)[:, None]
    shortfall = (0.5 - t).clamp(min=0.0)[:, None]
    delta = torch.cat([spill * (c_front - c_other), shortfall * (c_other - c_front)])
    return flat.index_add(0, torch.cat([other, front]), delta).reshape(color.shape)
