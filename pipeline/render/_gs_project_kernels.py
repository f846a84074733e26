"""Gaussian splatting, numba half of the projection: 3D Gaussians -> per-view 2D means, conics, features, radii.

The same equations as ``gaussian_project.project_gaussians`` and ``facing_normals`` (which stay as the pure-torch
twin the reference renderer uses), computed per Gaussian in one pass with a hand-written backward. In torch these
are some sixty small ops over ``[B, N, ...]`` tensors, each a graph node, and their autograd backward cost more
than the compositing at the splats stage's image sizes.

Per Gaussian ``n`` and view ``b`` (3DGS, Kerbl et al. 2023, eq. 5-6): ``Sigma = M M^T`` with ``M = R(q) diag(s)``;
``T = J W`` with ``J`` the perspective Jacobian at the (frustum-clamped) camera point; ``cov2d = T Sigma T^T``
plus the pixel filter ``filter_px2`` (its opacity compensation is taken from the conic in torch); the conic is
its inverse. The normal is ``R``'s column of the smallest scale, turned to face the camera.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Same constants as gaussian_project (imported there from here would create a cycle of meaning, not of code).
FRUSTUM_SLACK = 1.3
CUTOFF_SIGMA = 3.0
_NORM_EPS = 1e-12  # torch.nn.functional.normalize's default


@njit(cache=True, nogil=True, inline="always")
def _rotation(quats, n):
    """Unit quaternion (w, x, y, z), its pre-normalisation length, and the 9 entries of its rotation, row-major."""
    qw, qx, qy, qz = quats[n, 0], quats[n, 1], quats[n, 2], quats[n, 3]
    norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    inv = 1.0 / max(norm, _NORM_EPS)
    w, x, y, z = qw * inv, qx * inv, qy * inv, qz * inv
    r = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
         2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
         2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
    return w, x, y, z, norm, r


@njit(cache=True, nogil=True, inline="always")
def _column(r, k):
    if k == 0:
        return r[0], r[3], r[6]
    if k == 1:
        return r[1], r[4], r[7]
    return r[2], r[5], r[8]


@njit(cache=True, nogil=True, inline="always")
def _shortest_axis(scales, n):
    """Index of the smallest scale; the first on ties (as torch.argmin)."""
    k = 0
    if scales[n, 1] < scales[n, k]:
        k = 1
    if scales[n, 2] < scales[n, k]:
        k = 2
    return k


@njit(cache=True, nogil=True)
def project_forward(means, quats, scales, rgb, world_to_cam, intrinsics, centers, width, height, near, filter_px2,
                    means2d, conics, features, radii, depth_key, n_begin, n_end):
    """Project Gaussians ``[n_begin, n_end)`` into every view.

    Args:
        means, quats, scales: ``[N, 3]``, ``[N, 4]`` (w-x-y-z, any norm), ``[N, 3]`` (linear, metres).
        rgb: ``[B, N, 3]`` colour of each Gaussian in each view (copied into ``features``).
        world_to_cam: ``[B, 4, 4]``; intrinsics: ``[B, 4]`` ``fx, fy, cx, cy``; centers: ``[B, 3]`` camera centres.
        near: near plane (camera z, metres); Gaussians not beyond it get radius 0.
        filter_px2: pixel low-pass variance added to each projected covariance.
        means2d ``[B, N, 2]``, conics ``[B, N, 3]``, features ``[B, N, 7]`` (RGB, depth, normal), radii ``[B, N]``
        int64 and depth_key ``[B, N]`` (depth, +inf where not drawn): outputs.
    """
    n_views = world_to_cam.shape[0]
    for n in range(n_begin, n_end):
        _, _, _, _, _, r = _rotation(quats, n)
        s0, s1, s2 = scales[n, 0], scales[n, 1], scales[n, 2]
        # M = R diag(s); Sigma = M M^T (symmetric: six entries).
        m00, m01, m02 = r[0] * s0, r[1] * s1, r[2] * s2
        m10, m11, m12 = r[3] * s0, r[4] * s1, r[5] * s2
        m20, m21, m22 = r[6] * s0, r[7] * s1, r[8] * s2
        v00 = m00 * m00 + m01 * m01 + m02 * m02
        v01 = m00 * m10 + m01 * m11 + m02 * m12
        v02 = m00 * m20 + m01 * m21 + m02 * m22
        v11 = m10 * m10 + m11 * m11 + m12 * m12
        v12 = m10 * m20 + m11 * m21 + m12 * m22
        v22 = m20 * m20 + m21 * m21 + m22 * m22
        k = _shortest_axis(scales, n)
        ax, ay, az = _column(r, k)
        px, py, pz = means[n, 0], means[n, 1], means[n, 2]
        for b in range(n_views):
            fx, fy, cx, cy = intrinsics[b, 0], intrinsics[b, 1], intrinsics[b, 2], intrinsics[b, 3]
            w = world_to_cam[b]
            x = w[0, 0] * px + w[0, 1] * py + w[0, 2] * pz + w[0, 3]
            y = w[1, 0] * px + w[1, 1] * py + w[1, 2] * pz + w[1, 3]
            z = w[2, 0] * px + w[2, 1] * py + w[2, 2] * pz + w[2, 3]
            for ch in range(3):
                features[b, n, ch] = rgb[b, n, ch]
            features[b, n, 3] = z
            to_cam = ax * (centers[b, 0] - px) + ay * (centers[b, 1] - py) + az * (centers[b, 2] - pz)
            sign = 1.0 if to_cam >= 0.0 else -1.0
            features[b, n, 4] = sign * ax
            features[b, n, 5] = sign * ay
            features[b, n, 6] = sign * az
            radii[b, n] = 0
            depth_key[b, n] = np.inf
            if not z > near:
                means2d[b, n, 0] = fx * x + cx  # what the torch twin gives (z replaced by 1); never drawn
                means2d[b, n, 1] = fy * y + cy
                conics[b, n, 0] = 0.0
                conics[b, n, 1] = 0.0
                conics[b, n, 2] = 0.0
                continue
            inv_z = 1.0 / z
            means2d[b, n, 0] = fx * x * inv_z + cx
            means2d[b, n, 1] = fy * y * inv_z + cy
            lim_x = FRUSTUM_SLACK * 0.5 * width / fx
            lim_y = FRUSTUM_SLACK * 0.5 * height / fy
            tx = min(max(x * inv_z, -lim_x), lim_x) * z
            ty = min(max(y * inv_z, -lim_y), lim_y) * z
            j00, j02 = fx * inv_z, -fx * tx * inv_z * inv_z
            j11, j12 = fy * inv_z, -fy * ty * inv_z * inv_z
            # T = J W (2 x 3)
            t00 = j00 * w[0, 0] + j02 * w[2, 0]
            t01 = j00 * w[0, 1] + j02 * w[2, 1]
            t02 = j00 * w[0, 2] + j02 * w[2, 2]
            t10 = j11 * w[1, 0] + j12 * w[2, 0]
            t11 = j11 * w[1, 1] + j12 * w[2, 1]
            t12 = j11 * w[1, 2] + j12 * w[2, 2]
            # T Sigma
            u00 = t00 * v00 + t01 * v01 + t02 * v02
            u01 = t00 * v01 + t01 * v11 + t02 * v12
            u02 = t00 * v02 + t01 * v12 + t02 * v22
            u10 = t10 * v00 + t11 * v01 + t12 * v02
            u11 = t10 * v01 + t11 * v11 + t12 * v12
            u12 = t10 * v02 + t11 * v12 + t12 * v22
            a = u00 * t00 + u01 * t01 + u02 * t02 + filter_px2
            bb = u00 * t10 + u01 * t11 + u02 * t12
            c = u10 * t10 + u11 * t11 + u12 * t12 + filter_px2
            det = a * c - bb * bb
            if not det > 0.0:
                conics[b, n, 0] = c
                conics[b, n, 1] = -bb
                conics[b, n, 2] = a
                continue
            inv_det = 1.0 / det
            conics[b, n, 0] = c * inv_det
            conics[b, n, 1] = -bb * inv_det
            conics[b, n, 2] = a * inv_det
            mid = 0.5 * (a + c)
            lam_max = mid + math.sqrt(max(mid * mid - det, 0.1))
            radius = int(math.ceil(CUTOFF_SIGMA * math.sqrt(lam_max)))
            radii[b, n] = radius
            if radius > 0:
                depth_key[b, n] = z


@njit(cache=True, nogil=True)
def project_backward(means, quats, scales, world_to_cam, intrinsics, centers, width, height, filter_px2, radii,
                     grad_means2d, grad_conics, grad_features, grad_means, grad_quats, grad_scales, n_begin, n_end):
    """Gradients w.r.t. ``means``, ``quats`` and ``scales`` of Gaussians ``[n_begin, n_end)`` (summed over views).

    ``grad_features`` is ``[B, N, 7]``; its RGB part is the colours' gradient and is handled by the caller. Only
    drawn Gaussians (radius > 0) receive gradients, as in the forward nothing else reaches a pixel. The forward
    quantities are recomputed here: a few dozen flops per Gaussian and view, cheaper than storing them.
    """
    n_views = world_to_cam.shape[0]
    for n in range(n_begin, n_end):
        w_q, x_q, y_q, z_q, q_norm, r = _rotation(quats, n)
        s0, s1, s2 = scales[n, 0], scales[n, 1], scales[n, 2]
        m00, m01, m02 = r[0] * s0, r[1] * s1, r[2] * s2
        m10, m11, m12 = r[3] * s0, r[4] * s1, r[5] * s2
        m20, m21, m22 = r[6] * s0, r[7] * s1, r[8] * s2
        v00 = m00 * m00 + m01 * m01 + m02 * m02
        v01 = m00 * m10 + m01 * m11 + m02 * m12
        v02 = m00 * m20 + m01 * m21 + m02 * m22
        v11 = m10 * m10 + m11 * m11 + m12 * m12
        v12 = m10 * m20 + m11 * m21 + m12 * m22
        v22 = m20 * m20 + m21 * m21 + m22 * m22
        k = _shortest_axis(scales, n)
        ax, ay, az = _column(r, k)
        px, py, pz = means[n, 0], means[n, 1], means[n, 2]
        # Accumulated over views: d Sigma (symmetric, as dL = sum g_ij dSigma_ij), d axis, d mean.
        gv00 = gv01 = gv02 = gv11 = gv12 = gv22 = 0.0
        gax = gay = gaz = 0.0
        gpx = gpy = gpz = 0.0
        drawn = False
        for b in range(n_views):
            if radii[b, n] <= 0:
                continue
            drawn = True
            fx, fy = intrinsics[b, 0], intrinsics[b, 1]
            w = world_to_cam[b]
            x = w[0, 0] * px + w[0, 1] * py + w[0, 2] * pz + w[0, 3]
            y = w[1, 0] * px + w[1, 1] * py + w[1, 2] * pz + w[1, 3]
            z = w[2, 0] * px + w[2, 1] * py + w[2, 2] * pz + w[2, 3]
            inv_z = 1.0 / z
            lim_x = FRUSTUM_SLACK * 0.5 * width / fx
            lim_y = FRUSTUM_SLACK * 0.5 * height / fy
            ux, uy = x * inv_z, y * inv_z
            clamp_x = 1.0 if ux > lim_x else (-1.0 if ux < -lim_x else 0.0)
            clamp_y = 1.0 if uy > lim_y else (-1.0 if uy < -lim_y else 0.0)
            tx = min(max(ux, -lim_x), lim_x) * z
            ty = min(max(uy, -lim_y), lim_y) * z
            j00, j02 = fx * inv_z, -fx * tx * inv_z * inv_z
            j11, j12 = fy * inv_z, -fy * ty * inv_z * inv_z
            t00 = j00 * w[0, 0] + j02 * w[2, 0]
            t01 = j00 * w[0, 1] + j02 * w[2, 1]
            t02 = j00 * w[0, 2] + j02 * w[2, 2]
            t10 = j11 * w[1, 0] + j12 * w[2, 0]
            t11 = j11 * w[1, 1] + j12 * w[2, 1]
            t12 = j11 * w[1, 2] + j12 * w[2, 2]
            u00 = t00 * v00 + t01 * v01 + t02 * v02
            u01 = t00 * v01 + t01 * v11 + t02 * v12
            u02 = t00 * v02 + t01 * v12 + t02 * v22
            u10 = t10 * v00 + t11 * v01 + t12 * v02
            u11 = t10 * v01 + t11 * v11 + t12 * v12
            u12 = t10 * v02 + t11 * v12 + t12 * v22
            a = u00 * t00 + u01 * t01 + u02 * t02 + filter_px2
            bb = u00 * t10 + u01 * t11 + u02 * t12
            c = u10 * t10 + u11 * t11 + u12 * t12 + filter_px2
            det = a * c - bb * bb
            inv_det2 = 1.0 / (det * det)
            # conic = (c, -b, a) / det  ->  d cov2d entries (a, b, c).
            g_ca, g_cb, g_cc = grad_conics[b, n, 0], grad_conics[b, n, 1], grad_conics[b, n, 2]
            ga = (-c * c * g_ca + bb * c * g_cb - bb * bb * g_cc) * inv_det2
            gc = (-bb * bb * g_ca + a * bb * g_cb - a * a * g_cc) * inv_det2
            gb = (2.0 * bb * c * g_ca - (det + 2.0 * bb * bb) * g_cb + 2.0 * a * bb * g_cc) * inv_det2
            # Symmetric G with dL = tr(G^T d cov2d): off-diagonals carry half of gb each.
            h = 0.5 * gb
            # d Sigma += T^T G T
            gt0x = ga * t00 + h * t10  # (G T)[0, :]
            gt0y = ga * t01 + h * t11
            gt0z = ga * t02 + h * t12
            gt1x = h * t00 + gc * t10  # (G T)[1, :]
            gt1y = h * t01 + gc * t11
            gt1z = h * t02 + gc * t12
            gv00 += t00 * gt0x + t10 * gt1x
            gv01 += t00 * gt0y + t10 * gt1y
            gv02 += t00 * gt0z + t10 * gt1z
            gv11 += t01 * gt0y + t11 * gt1y
            gv12 += t01 * gt0z + t11 * gt1z
            gv22 += t02 * gt0z + t12 * gt1z
            # d T = 2 G T Sigma
            dt00 = 2.0 * (gt0x * v00 + gt0y * v01 + gt0z * v02)
            dt01 = 2.0 * (gt0x * v01 + gt0y * v11 + gt0z * v12)
            dt02 = 2.0 * (gt0x * v02 + gt0y * v12 + gt0z * v22)
            dt10 = 2.0 * (gt1x * v00 + gt1y * v01 + gt1z * v02)
            dt11 = 2.0 * (gt1x * v01 + gt1y * v11 + gt1z * v12)
            dt12 = 2.0 * (gt1x * v02 + gt1y * v12 + gt1z * v22)
            # T = J W  ->  d J = d T W^T (only the four non-constant entries)
            dj00 = dt00 * w[0, 0] + dt01 * w[0, 1] + dt02 * w[0, 2]
            dj02 = dt00 * w[2, 0] + dt01 * w[2, 1] + dt02 * w[2, 2]
            dj11 = dt10 * w[1, 0] + dt11 * w[1, 1] + dt12 * w[1, 2]
            dj12 = dt10 * w[2, 0] + dt11 * w[2, 1] + dt12 * w[2, 2]
            inv_z2 = inv_z * inv_z
            gx = 0.0
            gy = 0.0
            gz = -(dj00 * fx + dj11 * fy) * inv_z2
            gz += 2.0 * (dj02 * fx * tx + dj12 * fy * ty) * inv_z2 * inv_z
            gtx = -dj02 * fx * inv_z2
            gty = -dj12 * fy * inv_z2
            if clamp_x == 0.0:
                gx += gtx
            else:
                gz += gtx * clamp_x * lim_x
            if clamp_y == 0.0:
                gy += gty
            else:
                gz += gty * clamp_y * lim_y
            # Pixel mean u = fx x / z + cx, v = fy y / z + cy; and the depth feature.
            gu, gvv = grad_means2d[b, n, 0], grad_means2d[b, n, 1]
            gx += gu * fx * inv_z
            gy += gvv * fy * inv_z
            gz += -(gu * fx * x + gvv * fy * y) * inv_z2 + grad_features[b, n, 3]
            # camera point = W p + t
            gpx += w[0, 0] * gx + w[1, 0] * gy + w[2, 0] * gz
            gpy += w[0, 1] * gx + w[1, 1] * gy + w[2, 1] * gz
            gpz += w[0, 2] * gx + w[1, 2] * gy + w[2, 2] * gz
            to_cam = ax * (centers[b, 0] - px) + ay * (centers[b, 1] - py) + az * (centers[b, 2] - pz)
            sign = 1.0 if to_cam >= 0.0 else -1.0
            gax += sign * grad_features[b, n, 4]
            gay += sign * grad_features[b, n, 5]
            gaz += sign * grad_features[b, n, 6]
        if not drawn:
            continue
        grad_means[n, 0] = gpx
        grad_means[n, 1] = gpy
        grad_means[n, 2] = gpz
        # Sigma = M M^T  ->  d M = 2 dSigma M  (dSigma symmetric)
        dm00 = 2.0 * (gv00 * m00 + gv01 * m10 + gv02 * m20)
        dm01 = 2.0 * (gv00 * m01 + gv01 * m11 + gv02 * m21)
        dm02 = 2.0 * (gv00 * m02 + gv01 * m12 + gv02 * m22)
        dm10 = 2.0 * (gv01 * m00 + gv11 * m10 + gv12 * m20)
        dm11 = 2.0 * (gv01 * m01 + gv11 * m11 + gv12 * m21)
        dm12 = 2.0 * (gv01 * m02 + gv11 * m12 + gv12 * m22)
        dm20 = 2.0 * (gv02 * m00 + gv12 * m10 + gv22 * m20)
        dm21 = 2.0 * (gv02 * m01 + gv12 * m11 + gv22 * m21)
        dm22 = 2.0 * (gv02 * m02 + gv12 * m12 + gv22 * m22)
        # M = R diag(s)
        grad_scales[n, 0] = dm00 * r[0] + dm10 * r[3] + dm20 * r[6]
        grad_scales[n, 1] = dm01 * r[1] + dm11 * r[4] + dm21 * r[7]
        grad_scales[n, 2] = dm02 * r[2] + dm12 * r[5] + dm22 * r[8]
        g0, g1, g2 = dm00 * s0, dm01 * s1, dm02 * s2
        g3, g4, g5 = dm10 * s0, dm11 * s1, dm12 * s2
        g6, g7, g8 = dm20 * s0, dm21 * s1, dm22 * s2
        # The normal is column k of R.
        if k == 0:
            g0, g3, g6 = g0 + gax, g3 + gay, g6 + gaz
        elif k == 1:
            g1, g4, g7 = g1 + gax, g4 + gay, g7 + gaz
        else:
            g2, g5, g8 = g2 + gax, g5 + gay, g8 + gaz
        w_, x_, y_, z_ = w_q, x_q, y_q, z_q
        gw = 2.0 * (-z_ * g1 + y_ * g2 + z_ * g3 - x_ * g5 - y_ * g6 + x_ * g7)
        gx_ = 2.0 * (y_ * g1 + z_ * g2 + y_ * g3 - 2.0 * x_ * g4 - w_ * g5 + z_ * g6 + w_ * g7
                     - 2.0 * x_ * g8)
        gy_ = 2.0 * (-2.0 * y_ * g0 + x_ * g1 + w_ * g2 + x_ * g3 + z_ * g5 - w_ * g6 + z_ * g7
                     - 2.0 * y_ * g8)
        gz_ = 2.0 * (-2.0 * z_ * g0 - w_ * g1 + x_ * g2 + w_ * g3 - 2.0 * z_ * g4 + y_ * g5
                     + x_ * g6 + y_ * g7)
        # q_hat = q / max(|q|, eps)
        if q_norm > _NORM_EPS:
            dot = w_ * gw + x_ * gx_ + y_ * gy_ + z_ * gz_
            inv = 1.0 / q_norm
            grad_quats[n, 0] = (gw - w_ * dot) * inv
            grad_quats[n, 1] = (gx_ - x_ * dot) * inv
            grad_quats[n, 2] = (gy_ - y_ * dot) * inv
            grad_quats[n, 3] = (gz_ - z_ * dot) * inv
        else:
            grad_quats[n, 0] = gw / _NORM_EPS
            grad_quats[n, 1] = gx_ / _NORM_EPS
            grad_quats[n, 2] = gy_ / _NORM_EPS
            grad_quats[n, 3] = gz_ / _NORM_EPS
