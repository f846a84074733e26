"""Numba halves of the mesh ops' differentiable parts: barycentrics and vertex normals, forward and backward.

In torch each of these is a dozen ops over ``[P, 3, 3]`` or ``[F, 3, 3]`` gathers whose autograd backward is an
``index_put`` with accumulation, slow on CPU; here each is one pass forward and one scatter pass backward. The
torch formulations stay beside them (``mesh_raster.perspective_barycentrics_torch``,
``mesh_views.vertex_normals_torch``) as the twins the tests compare against.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_NORM_EPS = 1e-12  # torch.nn.functional.normalize's default, as vertex_normals uses


@njit(cache=True, nogil=True)
def barycentrics_forward(verts_clip, faces, fg_index, fg_face, height, width, out):
    """``out [P, 3]``: perspective-correct barycentrics of pixel centres ``fg_index`` on triangles ``fg_face``.

    With clip columns ``c_k = (x_k, y_k, w_k)`` and the pixel's homogeneous NDC point ``q``, ``b_k`` is
    proportional to ``(c_{k+1} x c_{k+2}) . q``.
    """
    pixels = height * width
    for p in range(len(fg_index)):
        view = fg_index[p] // pixels
        pix = fg_index[p] - view * pixels
        row = pix // width
        col = pix - row * width
        qx = (2.0 * col + 1.0) / width - 1.0
        qy = (2.0 * row + 1.0) / height - 1.0
        f = fg_face[p]
        i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
        x0, y0, w0 = verts_clip[view, i0, 0], verts_clip[view, i0, 1], verts_clip[view, i0, 3]
        x1, y1, w1 = verts_clip[view, i1, 0], verts_clip[view, i1, 1], verts_clip[view, i1, 3]
        x2, y2, w2 = verts_clip[view, i2, 0], verts_clip[view, i2, 1], verts_clip[view, i2, 3]
        # (c_a x c_b) . q with q = (qx, qy, 1)
        b0 = (y1 * w2 - w1 * y2) * qx + (w1 * x2 - x1 * w2) * qy + (x1 * y2 - y1 * x2)
        b1 = (y2 * w0 - w2 * y0) * qx + (w2 * x0 - x2 * w0) * qy + (x2 * y0 - y2 * x0)
        b2 = (y0 * w1 - w0 * y1) * qx + (w0 * x1 - x0 * w1) * qy + (x0 * y1 - y0 * x1)
        inv = 1.0 / (b0 + b1 + b2)
        out[p, 0] = b0 * inv
        out[p, 1] = b1 * inv
        out[p, 2] = b2 * inv


@njit(cache=True, nogil=True)
def barycentrics_backward(verts_clip, faces, fg_index, fg_face, height, width, grad_bary, grad_clip):
    """Accumulate into ``grad_clip [B, V, 4]`` (zeros in) the gradient of ``barycentrics_forward``'s output.

    ``b = w / sum(w)`` gives ``dL/dw_j = (g_j - g . b) / sum(w)``; ``w_0 = c_1 . (c_2 x q) = c_2 . (q x c_1)``,
    and likewise for the other two, give each corner's gradient as a cross product.
    """
    pixels = height * width
    for p in range(len(fg_index)):
        view = fg_index[p] // pixels
        pix = fg_index[p] - view * pixels
        row = pix // width
        col = pix - row * width
        qx = (2.0 * col + 1.0) / width - 1.0
        qy = (2.0 * row + 1.0) / height - 1.0
        f = fg_face[p]
        i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
        x0, y0, w0 = verts_clip[view, i0, 0], verts_clip[view, i0, 1], verts_clip[view, i0, 3]
        x1, y1, w1 = verts_clip[view, i1, 0], verts_clip[view, i1, 1], verts_clip[view, i1, 3]
        x2, y2, w2 = verts_clip[view, i2, 0], verts_clip[view, i2, 1], verts_clip[view, i2, 3]
        b0 = (y1 * w2 - w1 * y2) * qx + (w1 * x2 - x1 * w2) * qy + (x1 * y2 - y1 * x2)
        b1 = (y2 * w0 - w2 * y0) * qx + (w2 * x0 - x2 * w0) * qy + (x2 * y0 - y2 * x0)
        b2 = (y0 * w1 - w0 * y1) * qx + (w0 * x1 - x0 * w1) * qy + (x0 * y1 - y0 * x1)
        inv = 1.0 / (b0 + b1 + b2)
        g0, g1, g2 = grad_bary[p, 0], grad_bary[p, 1], grad_bary[p, 2]
        mean = (g0 * b0 + g1 * b1 + g2 * b2) * inv
        d0, d1, d2 = (g0 - mean) * inv, (g1 - mean) * inv, (g2 - mean) * inv
        # d/dc_a of (c_a x c_b) . q is c_b x q; d/dc_b is q x c_a.
        # c x q for c = (x, y, w), q = (qx, qy, 1): (y - w qy, w qx - x, x qy - y qx)
        # corner 0: from b1 (as c_b of c_2 x c_0: q x c_2) and b2 (as c_a of c_0 x c_1: c_1 x q)
        gx0 = d1 * (qy * w2 - y2) + d2 * (y1 - w1 * qy)
        gy0 = d1 * (x2 - qx * w2) + d2 * (w1 * qx - x1)
        gw0 = d1 * (qx * y2 - qy * x2) + d2 * (x1 * qy - y1 * qx)
        # corner 1: from b2 (q x c_0) and b0 (c_2 x q)
        gx1 = d2 * (qy * w0 - y0) + d0 * (y2 - w2 * qy)
        gy1 = d2 * (x0 - qx * w0) + d0 * (w2 * qx - x2)
        gw1 = d2 * (qx * y0 - qy * x0) + d0 * (x2 * qy - y2 * qx)
        # corner 2: from b0 (q x c_1) and b1 (c_0 x q)
        gx2 = d0 * (qy * w1 - y1) + d1 * (y0 - w0 * qy)
        gy2 = d0 * (x1 - qx * w1) + d1 * (w0 * qx - x0)
        gw2 = d0 * (qx * y1 - qy * x1) + d1 * (x0 * qy - y0 * qx)
        grad_clip[view, i0, 0] += gx0
        grad_clip[view, i0, 1] += gy0
        grad_clip[view, i0, 3] += gw0
        grad_clip[view, i1, 0] += gx1
        grad_clip[view, i1, 1] += gy1
        grad_clip[view, i1, 3] += gw1
        grad_clip[view, i2, 0] += gx2
        grad_clip[view, i2, 1] += gy2
        grad_clip[view, i2, 3] += gw2


@njit(cache=True, nogil=True, inline="always")
def _edge(verts, b, start, end):
    return (verts[b, end, 0] - verts[b, start, 0], verts[b, end, 1] - verts[b, start, 1],
            verts[b, end, 2] - verts[b, start, 2])


@njit(cache=True, nogil=True)
def vertex_normals_forward(verts, faces, summed, out):
    """Area-weighted vertex normals of ``verts [B, V, 3]``: ``summed`` gets the sums of the faces' cross products
    at each vertex, ``out`` their unit vectors (``x / max(|x|, eps)``, as torch's ``normalize``)."""
    for b in range(verts.shape[0]):
        for v in range(verts.shape[1]):
            for k in range(3):
                summed[b, v, k] = 0.0
        for f in range(faces.shape[0]):
            i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
            e1x, e1y, e1z = _edge(verts, b, i0, i1)
            e2x, e2y, e2z = _edge(verts, b, i0, i2)
            nx = e1y * e2z - e1z * e2y
            ny = e1z * e2x - e1x * e2z
            nz = e1x * e2y - e1y * e2x
            for i in (i0, i1, i2):
                summed[b, i, 0] += nx
                summed[b, i, 1] += ny
                summed[b, i, 2] += nz
        for v in range(verts.shape[1]):
            length = math.sqrt(summed[b, v, 0] ** 2 + summed[b, v, 1] ** 2 + summed[b, v, 2] ** 2)
            inv = 1.0 / max(length, _NORM_EPS)
            for k in range(3):
                out[b, v, k] = summed[b, v, k] * inv


@njit(cache=True, nogil=True)
def vertex_normals_backward(verts, faces, summed, out, grad_out, grad_verts):
    """``grad_verts [B, V, 3]`` (zeros in) from ``grad_out``: through the normalisation, the sums and the crosses.

    For ``n = cross(e1, e2)``: ``dL/de1 = cross(e2, g)``, ``dL/de2 = cross(g, e1)``.
    """
    grad_sum = np.empty((verts.shape[1], 3), dtype=grad_out.dtype)
    for b in range(verts.shape[0]):
        for v in range(verts.shape[1]):
            length = math.sqrt(summed[b, v, 0] ** 2 + summed[b, v, 1] ** 2 + summed[b, v, 2] ** 2)
            gx, gy, gz = grad_out[b, v, 0], grad_out[b, v, 1], grad_out[b, v, 2]
            if length > _NORM_EPS:
                dot = gx * out[b, v, 0] + gy * out[b, v, 1] + gz * out[b, v, 2]
                inv = 1.0 / length
                grad_sum[v, 0] = (gx - out[b, v, 0] * dot) * inv
                grad_sum[v, 1] = (gy - out[b, v, 1] * dot) * inv
                grad_sum[v, 2] = (gz - out[b, v, 2] * dot) * inv
            else:
                grad_sum[v, 0] = gx / _NORM_EPS
                grad_sum[v, 1] = gy / _NORM_EPS
                grad_sum[v, 2] = gz / _NORM_EPS
        for f in range(faces.shape[0]):
            i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
            gx = grad_sum[i0, 0] + grad_sum[i1, 0] + grad_sum[i2, 0]
            gy = grad_sum[i0, 1] + grad_sum[i1, 1] + grad_sum[i2, 1]
            gz = grad_sum[i0, 2] + grad_sum[i1, 2] + grad_sum[i2, 2]
            e1x, e1y, e1z = _edge(verts, b, i0, i1)
            e2x, e2y, e2z = _edge(verts, b, i0, i2)
            # cross(e2, g) and cross(g, e1)
            a1x, a1y, a1z = e2y * gz - e2z * gy, e2z * gx - e2x * gz, e2x * gy - e2y * gx
            a2x, a2y, a2z = gy * e1z - gz * e1y, gz * e1x - gx * e1z, gx * e1y - gy * e1x
            grad_verts[b, i1, 0] += a1x
            grad_verts[b, i1, 1] += a1y
            grad_verts[b, i1, 2] += a1z
            grad_verts[b, i2, 0] += a2x
            grad_verts[b, i2, 1] += a2y
            grad_verts[b, i2, 2] += a2z
            grad_verts[b, i0, 0] -= a1x + a2x
            grad_verts[b, i0, 1] -= a1y + a2y
            grad_verts[b, i0, 2] -= a1z + a2z


@njit(cache=True, nogil=True)
def interpolate_forward(table, bary, corners, fg_index, out):
    """``out[fg_index[p]] = sum_k bary[p, k] table[corners[p, k]]``; ``out`` ``[B*H*W, C]`` zeros elsewhere."""
    n_channels = table.shape[1]
    for p in range(len(fg_index)):
        pixel = fg_index[p]
        r0, r1, r2 = corners[p, 0], corners[p, 1], corners[p, 2]
        b0, b1, b2 = bary[p, 0], bary[p, 1], bary[p, 2]
        for ch in range(n_channels):
            out[pixel, ch] = b0 * table[r0, ch] + b1 * table[r1, ch] + b2 * table[r2, ch]


@njit(cache=True, nogil=True)
def interpolate_backward(table, bary, corners, fg_index, grad_out, grad_table, grad_bary, want_table, want_bary):
    """Gradients of ``interpolate_forward``: scatter-add into ``grad_table`` (zeros in), ``grad_bary [P, 3]``."""
    n_channels = table.shape[1]
    for p in range(len(fg_index)):
        pixel = fg_index[p]
        for k in range(3):
            row = corners[p, k]
            weight = bary[p, k]
            dot = 0.0
            for ch in range(n_channels):
                g = grad_out[pixel, ch]
                if want_table:
                    grad_table[row, ch] += weight * g
                dot += g * table[row, ch]
            if want_bary:
                grad_bary[p, k] = dot
