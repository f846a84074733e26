"""Numba search for the pixel pairs a silhouette edge passes between (the discrete half of antialiasing)."""

from __future__ import annotations

import numpy as np
from numba import njit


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
                          vertex_edges, edge_is_silhouette, vertex_on_silhouette, rings):
    """A silhouette edge crossing the pair among the edges within ``rings`` (2 or 3) vertex rings of ``face``.

    The triangle at the nearer pixel centre is often not the one on the silhouette: near a contour the
    surface is foreshortened, and the thin triangles that touch it cover no pixel centre. Returns -1 if none.
    Vertices without a silhouette edge are not scanned (``vertex_on_silhouette``): the same edges are found
    in the same order, with most of the ring walk skipped.
    """
    for k in range(3):
        v = faces[face, k]
        if not vertex_on_silhouette[b, v]:
            continue
        for i in range(vertex_edge_start[v], vertex_edge_start[v + 1]):
            e = vertex_edges[i]
            if _edge_crosses(b, e, fr, fc, orow, ocol, horizontal, screen_xy, edges, edge_is_silhouette):
                return e
    for k in range(3):
        v = faces[face, k]
        for i in range(vertex_edge_start[v], vertex_edge_start[v + 1]):
            e = vertex_edges[i]
            u = edges[e, 0] if edges[e, 1] == v else edges[e, 1]
            if not vertex_on_silhouette[b, u]:
                continue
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
                if not vertex_on_silhouette[b, w]:
                    continue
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
    vertex_on_silhouette: np.ndarray,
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
        edge_is_silhouette: ``[B, E]`` bool; vertex_on_silhouette: ``[B, V]`` bool, True at the ends of those edges.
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
                        vertex_edges, edge_is_silhouette, vertex_on_silhouette, 3 if against_background else 2,
                    )
                    if edge < 0:
                        continue
                    found[b, n_found, 0] = (b * height + fr) * width + fc
                    found[b, n_found, 1] = (b * height + orow) * width + ocol
                    found[b, n_found, 2] = edge
                    found[b, n_found, 3] = 1 if horizontal else 0
                    n_found += 1
        counts[b] = n_found


@njit(cache=True, nogil=True)
def silhouettes(screen_xy, faces, edges, edge_faces, vertex_edge_start, vertex_edges, edge_is_silhouette,
                vertex_on_silhouette, face_near_silhouette, view_start, view_stop):
    """Per view: which edges are silhouettes, and which faces lie within two vertex rings of one.

    An edge is a silhouette when it is a boundary edge (``edge_faces[e, 1] < 0``) or when one of its faces turns
    its front to the camera and the other its back (the sign of the projected winding).

    Args:
        screen_xy: ``[B, V, 2]`` float64 vertex pixel positions.
        faces: ``[F, 3]`` int32; edges: ``[E, 2]`` int32; edge_faces: ``[E, 2]`` int64.
        edge_is_silhouette: ``[B, E]``, vertex_on_silhouette: ``[B, V]`` (an end of a silhouette edge) and
            face_near_silhouette: ``[B, F]`` bool outputs.
    """
    n_faces, n_edges = faces.shape[0], edges.shape[0]
    n_verts = len(vertex_edge_start) - 1
    facing = np.empty(n_faces, dtype=np.bool_)
    near = np.empty(n_verts, dtype=np.bool_)
    for b in range(view_start, view_stop):
        for f in range(n_faces):
            i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
            e1x, e1y = screen_xy[b, i1, 0] - screen_xy[b, i0, 0], screen_xy[b, i1, 1] - screen_xy[b, i0, 1]
            e2x, e2y = screen_xy[b, i2, 0] - screen_xy[b, i0, 0], screen_xy[b, i2, 1] - screen_xy[b, i0, 1]
            facing[f] = (e1x * e2y - e1y * e2x) > 0.0
        on_silhouette = vertex_on_silhouette[b]
        on_silhouette[:] = False
        for e in range(n_edges):
            left, right = edge_faces[e, 0], edge_faces[e, 1]
            sil = right < 0 or facing[left] != facing[right]
            edge_is_silhouette[b, e] = sil
            if sil:
                on_silhouette[edges[e, 0]] = True
                on_silhouette[edges[e, 1]] = True
        for v in range(n_verts):
            near[v] = on_silhouette[v]
            if not near[v]:
                for i in range(vertex_edge_start[v], vertex_edge_start[v + 1]):
                    e = vertex_edges[i]
                    if on_silhouette[edges[e, 0]] or on_silhouette[edges[e, 1]]:
                        near[v] = True
                        break
        for f in range(n_faces):
            face_near_silhouette[b, f] = near[faces[f, 0]] or near[faces[f, 1]] or near[faces[f, 2]]
