"""The renderers as they were before the kernel work of issue 5-7 (commit 9d0b624), kept only as a same-run baseline.

``python -m bench.render`` times each workload with the current ``pipeline.render`` and with this copy, so the
ratio is measured in one process on one machine state. Nothing in ``pipeline/`` imports this module.

Gaussians: torch projection / covariance / normals (``pipeline.render.gaussian_project``, autograd backward),
pixel-major tile compositing over 3-sigma squares (the kernels below, copied verbatim).
Mesh: the same numba z-buffer; barycentrics, vertex normals and interpolation in torch
(``perspective_barycentrics_torch``, ``vertex_normals_torch``, ``interpolate_torch``: the twins the pipeline keeps);
antialiasing with silhouettes in torch / numpy and the unpruned ring search (copied verbatim).
"""

from __future__ import annotations

import numpy as np
import torch
from numba import njit

from pipeline.errors import InvalidInput
from pipeline.render import _zbuffer
from pipeline.render._threads import run_chunks
from pipeline.render.antialias import MeshTopology, mesh_topology
from pipeline.render.cameras import Cameras
from pipeline.render.gaussians import _background, _outputs, _prepare
from pipeline.render.mesh_raster import (
    Raster,
    _check_faces,
    _clip_vertices,
    interpolate_torch,
    perspective_barycentrics_torch,
)
from pipeline.render.mesh_views import vertex_normals_torch as vertex_normals_previous  # noqa: F401 (re-export)

interpolate_previous = interpolate_torch

TILE_PX = 16
ALPHA_MIN = 1.0 / 255.0
ALPHA_MAX = 0.99
T_MIN = 1e-4
POWER_MIN = -4.5  # -CUTOFF_SIGMA^2 / 2


@njit(cache=True, nogil=True)
def _tile_range(mean, radius, tiles):
    lo = int(np.floor((mean - radius) / TILE_PX))
    hi = int(np.floor((mean + radius) / TILE_PX))
    return max(lo, 0), min(hi, tiles - 1)


@njit(cache=True, nogil=True)
def bin_gaussians(means2d, radii, order, n_views, n_per_view, tiles_x, tiles_y):
    """Tile lists, each sorted near to far.

    Args:
        means2d: ``[B*N, 2]`` pixel means; radii: ``[B*N]`` int64 (0 = skip).
        order: ``[B, N]`` int64 per-view indices (into ``0..N``) sorted by depth.
    Returns:
        tile_start ``[B*T + 1]`` int64 and entries ``[M]`` int64 flattened Gaussian indices.
    """
    n_tiles = tiles_x * tiles_y
    counts = np.zeros(n_views * n_tiles + 1, dtype=np.int64)
    for g in range(n_views * n_per_view):
        r = radii[g]
        if r <= 0:
            continue
        x0, x1 = _tile_range(means2d[g, 0], r, tiles_x)
        y0, y1 = _tile_range(means2d[g, 1], r, tiles_y)
        if x0 > x1 or y0 > y1:
            continue
        base = (g // n_per_view) * n_tiles
        for ty in range(y0, y1 + 1):
            for tx in range(x0, x1 + 1):
                counts[base + ty * tiles_x + tx + 1] += 1
    tile_start = np.cumsum(counts)
    fill = tile_start[:-1].copy()
    entries = np.empty(tile_start[-1], dtype=np.int64)
    for b in range(n_views):
        base = b * n_tiles
        for k in range(n_per_view):
            g = b * n_per_view + order[b, k]
            r = radii[g]
            if r <= 0:
                continue
            x0, x1 = _tile_range(means2d[g, 0], r, tiles_x)
            y0, y1 = _tile_range(means2d[g, 1], r, tiles_y)
            for ty in range(y0, y1 + 1):
                for tx in range(x0, x1 + 1):
                    t = base + ty * tiles_x + tx
                    entries[fill[t]] = g
                    fill[t] += 1
    return tile_start, entries


@njit(cache=True, nogil=True)
def pack_entries(means2d, conics, opacities, features, entries):
    """Per tile-list entry, the Gaussian's ``(x, y, a, b, c, opacity)`` ``[M, 6]`` and features ``[M, C]``.

    Copied into tile order so the compositing loops stream through memory instead of gathering.
    """
    n = len(entries)
    geometry = np.empty((n, 6), dtype=features.dtype)
    packed_features = np.empty((n, features.shape[1]), dtype=features.dtype)
    for i in range(n):
        g = entries[i]
        geometry[i, 0] = means2d[g, 0]
        geometry[i, 1] = means2d[g, 1]
        geometry[i, 2] = conics[g, 0]
        geometry[i, 3] = conics[g, 1]
        geometry[i, 4] = conics[g, 2]
        geometry[i, 5] = opacities[g]
        for ch in range(features.shape[1]):
            packed_features[i, ch] = features[g, ch]
    return geometry, packed_features


@njit(cache=True, nogil=True, fastmath=True)
def composite_forward(geometry, features, tile_start, tiles_x, tiles_y, height, width,
                      out_features, out_transmittance, out_last, tile_begin, tile_end):
    """Composite tiles ``[tile_begin, tile_end)`` (global ids) into the ``[B, H, W, ...]`` outputs.

    ``geometry [M, 6]`` and ``features [M, C]`` are per tile-list entry (``pack_entries``).

    ``out_last[b, y, x]`` gets one past the tile-list position of the last Gaussian composited (for backward).
    """
    n_channels = features.shape[1]
    n_tiles = tiles_x * tiles_y
    acc = np.zeros(n_channels, dtype=features.dtype)
    for t in range(tile_begin, tile_end):
        b = t // n_tiles
        local = t - b * n_tiles
        ty, tx = local // tiles_x, local % tiles_x
        start, stop = tile_start[t], tile_start[t + 1]
        for row in range(ty * TILE_PX, min((ty + 1) * TILE_PX, height)):
            py = row + 0.5
            for col in range(tx * TILE_PX, min((tx + 1) * TILE_PX, width)):
                px = col + 0.5
                trans = 1.0
                last = start
                for ch in range(n_channels):
                    acc[ch] = 0.0
                for i in range(start, stop):
                    dx = px - geometry[i, 0]
                    dy = py - geometry[i, 1]
                    power = -0.5 * (geometry[i, 2] * dx * dx + geometry[i, 4] * dy * dy) - geometry[i, 3] * dx * dy
                    if power > 0.0 or power < POWER_MIN:
                        continue
                    alpha = min(ALPHA_MAX, geometry[i, 5] * np.exp(power))
                    if alpha < ALPHA_MIN:
                        continue
                    next_trans = trans * (1.0 - alpha)
                    if next_trans < T_MIN:
                        break
                    weight = alpha * trans
                    for ch in range(n_channels):
                        acc[ch] += weight * features[i, ch]
                    trans = next_trans
                    last = i + 1
                for ch in range(n_channels):
                    out_features[b, row, col, ch] = acc[ch]
                out_transmittance[b, row, col] = trans
                out_last[b, row, col] = last


@njit(cache=True, nogil=True, fastmath=True)
def composite_backward(geometry, features, tile_start, tiles_x, tiles_y, height, width,
                       out_transmittance, out_last, grad_features_img, grad_transmittance_img,
                       grad_entries, tile_begin, tile_end):
    """Gradients per tile-list entry, ``grad_entries [M, 6 + C]``: d mean2d (2), d conic (3), d opacity, d f.

    Entries belong to one tile, and a tile to one thread, so there are no write races; the caller sums the
    rows of each Gaussian.
    """
    n_channels = features.shape[1]
    n_tiles = tiles_x * tiles_y
    rec = np.zeros(n_channels, dtype=features.dtype)
    for t in range(tile_begin, tile_end):
        b = t // n_tiles
        local = t - b * n_tiles
        ty, tx = local // tiles_x, local % tiles_x
        start = tile_start[t]
        for row in range(ty * TILE_PX, min((ty + 1) * TILE_PX, height)):
            py = row + 0.5
            for col in range(tx * TILE_PX, min((tx + 1) * TILE_PX, width)):
                px = col + 0.5
                final_trans = out_transmittance[b, row, col]
                grad_final_trans = grad_transmittance_img[b, row, col]
                trans = final_trans  # transmittance after the Gaussian being visited
                for ch in range(n_channels):
                    rec[ch] = 0.0
                for i in range(out_last[b, row, col] - 1, start - 1, -1):
                    dx = px - geometry[i, 0]
                    dy = py - geometry[i, 1]
                    a, bb, c = geometry[i, 2], geometry[i, 3], geometry[i, 4]
                    power = -0.5 * (a * dx * dx + c * dy * dy) - bb * dx * dy
                    if power > 0.0 or power < POWER_MIN:
                        continue
                    gauss = np.exp(power)
                    raw_alpha = geometry[i, 5] * gauss
                    alpha = min(ALPHA_MAX, raw_alpha)
                    if alpha < ALPHA_MIN:
                        continue
                    one_minus = 1.0 - alpha
                    trans_before = trans / one_minus
                    weight = alpha * trans_before
                    grad_alpha = 0.0
                    for ch in range(n_channels):
                        grad_c = grad_features_img[b, row, col, ch]
                        grad_entries[i, 6 + ch] += weight * grad_c
                        grad_alpha += (features[i, ch] - rec[ch]) * trans_before * grad_c
                        rec[ch] = alpha * features[i, ch] + one_minus * rec[ch]
                    grad_alpha -= grad_final_trans * final_trans / one_minus
                    trans = trans_before
                    if raw_alpha >= ALPHA_MAX:
                        continue  # clamped: alpha does not move with this Gaussian's parameters
                    grad_entries[i, 5] += gauss * grad_alpha
                    grad_power = alpha * grad_alpha
                    grad_entries[i, 0] += grad_power * (a * dx + bb * dy)
                    grad_entries[i, 1] += grad_power * (c * dy + bb * dx)
                    grad_entries[i, 2] += grad_power * (-0.5 * dx * dx)
                    grad_entries[i, 3] += grad_power * (-dx * dy)
                    grad_entries[i, 4] += grad_power * (-0.5 * dy * dy)


class _TileComposite(torch.autograd.Function):
    """Front-to-back compositing of flattened per-view Gaussians; see ``_gs_kernels``."""

    @staticmethod
    def forward(ctx, means2d, conics, opacities, features, radii, order, shape):
        n_views, n_per_view, height, width = shape
        tiles_x, tiles_y = -(-width // TILE_PX), -(-height // TILE_PX)
        arrays = [t.detach().cpu().contiguous().numpy() for t in (means2d, conics, opacities, features)]
        m2d, con, opa, feat = arrays
        tile_start, entries = bin_gaussians(m2d, radii.cpu().numpy(), order.cpu().numpy(), n_views, n_per_view,
                                              tiles_x, tiles_y)
        geometry, packed = pack_entries(m2d, con, opa, feat, entries)
        dtype = feat.dtype
        out_features = np.zeros((n_views, height, width, feat.shape[1]), dtype=dtype)
        out_trans = np.ones((n_views, height, width), dtype=dtype)
        out_last = np.zeros((n_views, height, width), dtype=np.int64)
        run_chunks(lambda begin, end: composite_forward(
            geometry, packed, tile_start, tiles_x, tiles_y, height, width, out_features, out_trans,
            out_last, begin, end), n_views * tiles_x * tiles_y, min_chunk=4)
        ctx.kernel_inputs = (geometry, packed, tile_start, entries, tiles_x, tiles_y, height, width)
        ctx.n_gaussians = len(m2d)
        ctx.kernel_outputs = (out_trans, out_last)
        ctx.device = means2d.device
        return torch.from_numpy(out_features).to(means2d.device), torch.from_numpy(out_trans).to(means2d.device)

    @staticmethod
    def backward(ctx, grad_features_img, grad_trans_img):
        geometry, packed, tile_start, entries, tiles_x, tiles_y, height, width = ctx.kernel_inputs
        out_trans, out_last = ctx.kernel_outputs
        dtype = torch.from_numpy(packed[:0]).dtype
        grad_f = grad_features_img.detach().cpu().to(dtype).contiguous().numpy()
        grad_t = grad_trans_img.detach().cpu().to(dtype).contiguous().numpy()
        n_channels = packed.shape[1]
        grad_entries = np.zeros((len(entries), 6 + n_channels), dtype=packed.dtype)
        n_tiles = len(tile_start) - 1
        run_chunks(lambda begin, end: composite_backward(
            geometry, packed, tile_start, tiles_x, tiles_y, height, width, out_trans, out_last,
            grad_f, grad_t, grad_entries, begin, end), n_tiles, min_chunk=4)
        per_gaussian = torch.zeros(ctx.n_gaussians, 6 + n_channels, dtype=grad_features_img.dtype)
        per_gaussian.index_add_(0, torch.from_numpy(entries), torch.from_numpy(grad_entries).to(per_gaussian.dtype))
        per_gaussian = per_gaussian.to(ctx.device)
        return (per_gaussian[:, 0:2], per_gaussian[:, 2:5], per_gaussian[:, 5], per_gaussian[:, 6:], None, None,
                None)


def render_gaussians_previous(means, quats, scales, opacities, colors, cameras: Cameras,
                              background=(0.0, 0.0, 0.0)) -> dict[str, torch.Tensor]:
    """``render_gaussians`` (CPU path) as of commit 9d0b624."""
    bg = _background(background, means.dtype, means.device)
    projected, features = _prepare(means, quats, scales, opacities, colors, cameras, "classic")  # as it was: 0.3 px^2
    n_views, n = len(cameras), means.shape[0]
    with torch.no_grad():
        depth_key = torch.where(projected.radii > 0, projected.depths, torch.full_like(projected.depths, np.inf))
        order = torch.argsort(depth_key, dim=1, stable=True)
    features_img, transmittance = _TileComposite.apply(
        projected.means2d.reshape(-1, 2), projected.conics.reshape(-1, 3),
        opacities[None].expand(n_views, -1).reshape(-1), features.reshape(n_views * n, features.shape[-1]),
        projected.radii.reshape(-1), order, (n_views, n, cameras.height, cameras.width),
    )
    return _outputs(features_img, transmittance, bg)


# ---- mesh: antialiasing as of commit 9d0b624 ----

@njit(cache=True, inline="always")
def _crossing(ax, ay, bx, by, front_x, front_y, other_x, other_y, horizontal):
    """Fraction along front->other where the edge a-b crosses the segment, or -1 if it does not."""
    if horizontal:
        if ay == by:
            return -1.0
        s = (front_y - ay) / (by - ay)
        if s < 0.0 or s > 1.0:
            return -1.0
        x_cross = ax + s * (bx - ax)
        t = (x_cross - front_x) / (other_x - front_x)
    else:
        if ax == bx:
            return -1.0
        s = (front_x - ax) / (bx - ax)
        if s < 0.0 or s > 1.0:
            return -1.0
        y_cross = ay + s * (by - ay)
        t = (y_cross - front_y) / (other_y - front_y)
    if t < 0.0 or t > 1.0:
        return -1.0
    return t


@njit(cache=True)
def _edge_crosses(b, e, fr, fc, orow, ocol, horizontal, screen_xy, edges, edge_is_silhouette):
    if not edge_is_silhouette[b, e]:
        return False
    va, vb = edges[e, 0], edges[e, 1]
    ax, ay = screen_xy[b, va, 0], screen_xy[b, va, 1]
    bx, by = screen_xy[b, vb, 0], screen_xy[b, vb, 1]
    if (abs(by - ay) >= abs(bx - ax)) != horizontal:
        return False
    return _crossing(ax, ay, bx, by, fc + 0.5, fr + 0.5, ocol + 0.5, orow + 0.5, horizontal) >= 0.0


@njit(cache=True)
def _silhouette_edge_near(b, face, fr, fc, orow, ocol, horizontal, screen_xy, faces, edges, vertex_edge_start,
                          vertex_edges, edge_is_silhouette, rings):
    """A silhouette edge crossing the pair among the edges within ``rings`` (2 or 3) vertex rings of ``face``.

    The triangle at the nearer pixel centre is often not the one on the silhouette: near a contour the
    surface is foreshortened, and the thin triangles that touch it cover no pixel centre. Returns -1 if none.
    """
    for k in range(3):
        v = faces[face, k]
        for i in range(vertex_edge_start[v], vertex_edge_start[v + 1]):
            e = vertex_edges[i]
            if _edge_crosses(b, e, fr, fc, orow, ocol, horizontal, screen_xy, edges, edge_is_silhouette):
                return e
    for k in range(3):
        v = faces[face, k]
        for i in range(vertex_edge_start[v], vertex_edge_start[v + 1]):
            e = vertex_edges[i]
            u = edges[e, 0] if edges[e, 1] == v else edges[e, 1]
            for j in range(vertex_edge_start[u], vertex_edge_start[u + 1]):
                e2 = vertex_edges[j]
                if _edge_crosses(b, e2, fr, fc, orow, ocol, horizontal, screen_xy, edges, edge_is_silhouette):
                    return e2
    if rings < 3:
        return -1
    for k in range(3):
        v = faces[face, k]
        for i in range(vertex_edge_start[v], vertex_edge_start[v + 1]):
            e = vertex_edges[i]
            u = edges[e, 0] if edges[e, 1] == v else edges[e, 1]
            for j in range(vertex_edge_start[u], vertex_edge_start[u + 1]):
                e2 = vertex_edges[j]
                w = edges[e2, 0] if edges[e2, 1] == u else edges[e2, 1]
                for m in range(vertex_edge_start[w], vertex_edge_start[w + 1]):
                    e3 = vertex_edges[m]
                    if _edge_crosses(b, e3, fr, fc, orow, ocol, horizontal, screen_xy, edges, edge_is_silhouette):
                        return e3
    return -1


@njit(cache=True, nogil=True)
def find_silhouette_pairs(
    face_id: np.ndarray,
    depth: np.ndarray,
    screen_xy: np.ndarray,
    faces: np.ndarray,
    edges: np.ndarray,
    vertex_edge_start: np.ndarray,
    vertex_edges: np.ndarray,
    edge_is_silhouette: np.ndarray,
    face_near_silhouette: np.ndarray,
    found: np.ndarray,
    counts: np.ndarray,
    view_start: int,
    view_stop: int,
) -> None:
    """Every neighbouring pixel pair that a silhouette edge of the nearer pixel's triangle separates.

    The edge is searched among the edges within two vertex rings of the nearer pixel's triangle (three
    where the other pixel is background). Each edge is handled by one pair direction only: horizontal pairs
    take edges steeper than 45 degrees, vertical pairs the others (counting both would double its gradient).

    Args:
        face_id: ``[B, H, W]`` int32, -1 background.
        depth: ``[B, H, W]`` float32 camera depth (ignored on background).
        screen_xy: ``[B, V, 2]`` float32 vertex pixel positions.
        faces: ``[F, 3]`` int32; edges: ``[E, 2]`` int32 vertex ids.
        vertex_edge_start, vertex_edges: CSR lists of the edges at each vertex (``[V + 1]``, ``[2E]`` int64).
        edge_is_silhouette: ``[B, E]`` bool.
        face_near_silhouette: ``[B, F]`` bool, False where no silhouette edge lies within two vertex rings of the
            face (then pairs between two covered pixels skip the search).
        found: ``[B, 2 H W, 4]`` int64 output rows ``(front pixel flat index, other pixel flat index, edge id,
            horizontal)``; counts: ``[B]`` int64 output, rows used per view.
    """
    height, width = face_id.shape[1], face_id.shape[2]
    for b in range(view_start, view_stop):
        n_found = 0
        for row in range(height):
            for col in range(width):
                for horizontal in (True, False):
                    other_row = row if horizontal else row + 1
                    other_col = col + 1 if horizontal else col
                    if other_row >= height or other_col >= width:
                        continue
                    fa = face_id[b, row, col]
                    fb = face_id[b, other_row, other_col]
                    if fa == fb:
                        continue
                    a_in_front = fb < 0 or (fa >= 0 and depth[b, row, col] <= depth[b, other_row, other_col])
                    if a_in_front:
                        front_face, fr, fc, orow, ocol = fa, row, col, other_row, other_col
                    else:
                        front_face, fr, fc, orow, ocol = fb, other_row, other_col, row, col
                    against_background = fa < 0 or fb < 0
                    if not against_background and not face_near_silhouette[b, front_face]:
                        continue
                    edge = _silhouette_edge_near(
                        b, front_face, fr, fc, orow, ocol, horizontal, screen_xy, faces, edges, vertex_edge_start,
                        vertex_edges, edge_is_silhouette, 3 if against_background else 2,
                    )
                    if edge < 0:
                        continue
                    found[b, n_found, 0] = (b * height + fr) * width + fc
                    found[b, n_found, 1] = (b * height + orow) * width + ocol
                    found[b, n_found, 2] = edge
                    found[b, n_found, 3] = 1 if horizontal else 0
                    n_found += 1
        counts[b] = n_found


def _screen_positions(verts_clip: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """``[B, V, 2]`` pixel positions of clip-space vertices (differentiable)."""
    w = verts_clip[..., 3:4]
    safe_w = torch.where(w.abs() > 1e-8, w, torch.ones_like(w))
    ndc = verts_clip[..., :2] / safe_w
    scale = torch.tensor([0.5 * width, 0.5 * height], dtype=verts_clip.dtype, device=verts_clip.device)
    return (ndc + 1.0) * scale


def silhouette_edges(screen_xy: torch.Tensor, faces: torch.Tensor, topology: MeshTopology) -> np.ndarray:
    """``[B, E]`` bool: boundary edges, and edges between a front- and a back-facing triangle in each view."""
    xy = screen_xy.detach().double()
    corners = xy[:, faces]  # [B, F, 3, 2]
    e1 = corners[:, :, 1] - corners[:, :, 0]
    e2 = corners[:, :, 2] - corners[:, :, 0]
    facing = (e1[..., 0] * e2[..., 1] - e1[..., 1] * e2[..., 0]) > 0  # [B, F]
    facing = facing.cpu().numpy()
    left, right = topology.edge_faces[:, 0], topology.edge_faces[:, 1]
    boundary = right < 0
    return boundary[None, :] | (facing[:, left] != facing[:, np.where(boundary, left, right)])


def _faces_near_silhouettes(is_silhouette: np.ndarray, faces: torch.Tensor, topology: MeshTopology) -> np.ndarray:
    """``[B, F]`` bool: faces with a vertex within one edge of a silhouette edge's end (the two-ring search area)."""
    n_views = is_silhouette.shape[0]
    n_verts = len(topology.vertex_edge_start) - 1
    on_silhouette = np.zeros((n_views, n_verts), dtype=bool)
    for v in range(n_views):
        ends = topology.edges[is_silhouette[v]].reshape(-1)
        on_silhouette[v, ends] = True
    near = on_silhouette.copy()
    a, e = topology.edges[:, 0], topology.edges[:, 1]
    for v in range(n_views):  # bincount, because a buffered |= would drop repeated vertex indices
        near[v] |= np.bincount(a, weights=on_silhouette[v, e], minlength=n_verts) > 0
        near[v] |= np.bincount(e, weights=on_silhouette[v, a], minlength=n_verts) > 0
    tri = faces.cpu().numpy()
    return near[:, tri].any(axis=-1)


def _find_pairs(raster: Raster, screen: torch.Tensor, faces: torch.Tensor, topology: MeshTopology) -> np.ndarray:
    """``[K, 5]`` int64 rows ``(view, front pixel, other pixel, edge, horizontal)`` for the blend."""
    b, h, w = raster.shape
    is_silhouette = silhouette_edges(screen, faces, topology)
    near = _faces_near_silhouettes(is_silhouette, faces, topology)
    face_id = raster.face_id.to(torch.int32).cpu().numpy()
    depth = interpolate_torch(raster.verts_clip[..., 3:4], raster)[..., 0].detach().float().cpu().numpy()
    screen_np = screen.float().cpu().numpy()
    faces_np = faces.to(torch.int32).cpu().numpy()
    found = np.empty((b, 2 * h * w, 4), dtype=np.int64)
    counts = np.zeros(b, dtype=np.int64)
    run_chunks(lambda start, stop: find_silhouette_pairs(
        face_id, depth, screen_np, faces_np, topology.edges, topology.vertex_edge_start, topology.vertex_edges,
        is_silhouette, near, found, counts, start, stop), b)
    rows = [np.concatenate([np.full((counts[v], 1), v, dtype=np.int64), found[v, :counts[v]]], axis=1)
            for v in range(b)]
    return np.concatenate(rows, axis=0)


def antialias_previous(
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
    topology = mesh_topology(faces) if topology is None else topology
    if topology.face_edges.shape[0] != faces.shape[0]:
        raise InvalidInput(f"topology: built for {topology.face_edges.shape[0]} faces, mesh has {faces.shape[0]}",
                           field="topology")
    screen = _screen_positions(verts_clip, h, w)
    with torch.no_grad():
        pairs = _find_pairs(raster, screen.detach(), faces, topology)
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


def rasterize_previous(verts_world: torch.Tensor, faces: torch.Tensor, cameras: Cameras) -> Raster:
    """``rasterize(verts_world, faces, cameras=cameras)`` (CPU path) as of commit 9d0b624."""
    height, width = cameras.height, cameras.width
    verts_clip = _clip_vertices(verts_world, cameras)
    faces = _check_faces(faces, verts_clip.shape[1])
    with torch.no_grad():
        clip = verts_clip.detach().float()
        w = clip[..., 3]
        valid = (w > 1e-8) & (clip[..., 2] >= -w)
        safe_w = torch.where(valid, w, torch.ones_like(w))
        screen = torch.stack([(clip[..., 0] / safe_w + 1.0) * (0.5 * width),
                              (clip[..., 1] / safe_w + 1.0) * (0.5 * height)], dim=-1)
        face_id_np = np.full((verts_clip.shape[0], height, width), -1, dtype=np.int32)
        screen_np, ndc_z_np = screen.cpu().numpy(), (clip[..., 2] / safe_w).cpu().numpy()
        valid_np, faces_np = valid.cpu().numpy(), faces.cpu().numpy().astype(np.int32)
        run_chunks(lambda start, stop: _zbuffer.zbuffer_faces(screen_np, ndc_z_np, valid_np, faces_np,
                                                              face_id_np, start, stop), len(face_id_np))
    face_id = torch.from_numpy(face_id_np).long().to(verts_clip.device)
    fg_index = torch.nonzero(face_id.reshape(-1) >= 0).squeeze(1)
    fg_face = face_id.reshape(-1)[fg_index]
    fg_bary = perspective_barycentrics_torch(verts_clip, faces, fg_index, fg_face, height, width)
    return Raster(face_id=face_id, verts_clip=verts_clip, faces=faces, fg_index=fg_index, fg_face=fg_face,
                  fg_bary=fg_bary)
