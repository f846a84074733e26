"""Gaussian splatting, torch half: 3D Gaussians -> per-view 2D means, conics, depths, colours and normals.

Follows 3D Gaussian Splatting (Kerbl et al. 2023, eq. 5-6): ``Sigma = R S S^T R^T``, projected with the
Jacobian of the perspective map, ``Sigma' = J W Sigma W^T J^T``, then low-passed by a pixel filter with its opacity
compensated (Mip-Splatting's 2D filter, Yu et al. 2024; ``filter_compensation``). Everything here is
differentiable by autograd; the compositing kernels take over from its outputs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from pipeline.errors import InvalidInput
from pipeline.render.cameras import Cameras

# Pixel low-pass added to each projected covariance (px^2), per rasterize mode:
# - "antialiased" (default): the variance of the 2 x 2 supersampling the guide's reference views use (samples at
#   +-1/4 px), with the opacity compensated (``filter_compensation``). 3DGS's plain 0.3 fattens every Gaussian
#   smaller than a pixel: print edges blurred, held-out PSNR of stripes 3.6 dB lower (BENCHMARKS.md, Gaussians).
# - "classic": 3DGS's 0.3 px^2 without compensation, for Gaussians trained that way (most 3DGS PLYs).
FILTER_PX2 = {"antialiased": 0.0625, "classic": 0.3}
COMPENSATED = {"antialiased": True, "classic": False}
# The Jacobian is evaluated at most this far outside the view frustum (x/z clamped), as 3DGS does.
FRUSTUM_SLACK = 1.3
# Gaussians are cut off at this Mahalanobis radius; tiles are assigned by the matching circle.
CUTOFF_SIGMA = 3.0

# Real spherical-harmonics constants (degrees 0-3), the basis 3DGS stores in f_dc / f_rest.
SH_C0 = 0.28209479177387814
SH_C1 = 0.4886025119029199
SH_C2 = (1.0925484305920792, -1.0925484305920792, 0.31539156525252005, -1.0925484305920792, 0.5462742152960396)
SH_C3 = (-0.5900435899266435, 2.890611442640554, -0.4570457994644658, 0.3731763325901154, -0.4570457994644658,
         1.445305721320277, -0.5900435899266435)


@dataclass(frozen=True)
class ProjectedGaussians:
    """Per-view screen-space Gaussians, all ``[B, N, ...]``.

    Attributes:
        means2d: ``[B, N, 2]`` pixel coordinates (u right, v down).
        conics: ``[B, N, 3]`` inverse 2D covariance ``(a, b, c)``: power = -(a dx^2 + c dy^2) / 2 - b dx dy.
        depths: ``[B, N]`` camera z in metres.
        radii: ``[B, N]`` int bounding radius in pixels (0 = not drawn).
    """

    means2d: torch.Tensor
    conics: torch.Tensor
    depths: torch.Tensor
    radii: torch.Tensor


def quat_to_rotmat(quats: torch.Tensor) -> torch.Tensor:
    """``[N, 4]`` w-x-y-z quaternions (any norm) -> ``[N, 3, 3]`` rotation matrices."""
    w, x, y, z = torch.nn.functional.normalize(quats, dim=-1).unbind(-1)
    return torch.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ], dim=-1).reshape(quats.shape[:-1] + (3, 3))


def covariances(quats: torch.Tensor, scales: torch.Tensor) -> torch.Tensor:
    """``[N, 3, 3]`` world covariances from ``quats [N, 4]`` and linear ``scales [N, 3]`` (metres)."""
    rs = quat_to_rotmat(quats) * scales[:, None, :]
    return rs @ rs.transpose(-1, -2)


def filter_px2(rasterize_mode: str) -> float:
    """The pixel filter's variance for ``rasterize_mode`` ("antialiased" or "classic")."""
    if rasterize_mode not in FILTER_PX2:
        raise InvalidInput(f"rasterize_mode: expected one of {sorted(FILTER_PX2)}, got {rasterize_mode!r}",
                           field="rasterize_mode")
    return FILTER_PX2[rasterize_mode]


def project_gaussians(means: torch.Tensor, quats: torch.Tensor, scales: torch.Tensor,
                      cameras: Cameras, rasterize_mode: str = "antialiased") -> ProjectedGaussians:
    """Project ``N`` Gaussians into every camera; those behind the near plane get radius 0."""
    dilation_px2 = filter_px2(rasterize_mode)
    rot = cameras.rotations.to(means.dtype)  # [B, 3, 3]
    cam = cameras.world_to_camera_points(means)  # [B, N, 3]
    x, y, z = cam.unbind(-1)
    fx, fy = cameras.fx.to(means.dtype)[:, None], cameras.fy.to(means.dtype)[:, None]
    cx, cy = cameras.cx.to(means.dtype)[:, None], cameras.cy.to(means.dtype)[:, None]
    in_front = z > cameras.near_m
    safe_z = torch.where(in_front, z, torch.ones_like(z))
    lim_x = FRUSTUM_SLACK * 0.5 * cameras.width / fx
    lim_y = FRUSTUM_SLACK * 0.5 * cameras.height / fy
    tx = torch.minimum(torch.maximum(x / safe_z, -lim_x), lim_x) * safe_z
    ty = torch.minimum(torch.maximum(y / safe_z, -lim_y), lim_y) * safe_z
    zeros = torch.zeros_like(safe_z)
    jac = torch.stack([fx / safe_z, zeros, -fx * tx / safe_z**2,
                       zeros, fy / safe_z, -fy * ty / safe_z**2], dim=-1).reshape(*z.shape, 2, 3)
    t = jac @ rot[:, None]  # [B, N, 2, 3]
    cov2d = t @ covariances(quats, scales)[None] @ t.transpose(-1, -2)
    a = cov2d[..., 0, 0] + dilation_px2
    b = cov2d[..., 0, 1]
    c = cov2d[..., 1, 1] + dilation_px2
    det = a * c - b * b
    ok = in_front & (det > 0)
    safe_det = torch.where(ok, det, torch.ones_like(det))
    conics = torch.stack([c / safe_det, -b / safe_det, a / safe_det], dim=-1)
    with torch.no_grad():
        mid = 0.5 * (a + c)
        lam_max = mid + torch.sqrt(torch.clamp(mid * mid - det, min=0.1))
        radii = torch.ceil(CUTOFF_SIGMA * torch.sqrt(lam_max)).to(torch.int64)
        radii = torch.where(ok, radii, torch.zeros_like(radii))
    means2d = torch.stack([fx * x / safe_z + cx, fy * y / safe_z + cy], dim=-1)
    return ProjectedGaussians(means2d=means2d, conics=conics, depths=z, radii=radii)


def filter_compensation(conics: torch.Tensor, rasterize_mode: str = "antialiased") -> torch.Tensor:
    """``[...]`` opacity factor ``sqrt(det(Sigma') / det(Sigma' + s I))`` of each filtered 2D Gaussian.

    With it the filter spreads a small Gaussian's ink over more pixels instead of adding ink, so a sub-pixel
    Gaussian dims rather than grows. Computed from the conic (the inverse of ``Sigma' + s I``) alone:
    ``det(Sigma') / det(Sigma' + s I) = 1 - s tr(conic) + s^2 det(conic)``. 1 in the "classic" mode.
    """
    s = filter_px2(rasterize_mode)
    if not COMPENSATED[rasterize_mode]:
        return torch.ones_like(conics[..., 0])
    c0, c1, c2 = conics.unbind(-1)
    ratio = 1.0 - s * (c0 + c2) + s * s * (c0 * c2 - c1 * c1)
    # A degenerate (zero-area) Gaussian has ratio 0 and vanishes; the floor keeps sqrt's gradient finite.
    return torch.sqrt(torch.clamp(ratio, min=1e-12))


def facing_normals(means: torch.Tensor, quats: torch.Tensor, scales: torch.Tensor,
                   cameras: Cameras) -> torch.Tensor:
    """``[B, N, 3]`` world normal of each Gaussian: its shortest axis, flipped to face each camera."""
    rot = quat_to_rotmat(quats)  # columns are the Gaussian's axes
    shortest = torch.argmin(scales.detach(), dim=-1)
    axis = torch.gather(rot, 2, shortest[:, None, None].expand(-1, 3, 1)).squeeze(-1)  # [N, 3]
    to_camera = cameras.centers.to(means.dtype)[:, None, :] - means[None]
    sign = torch.where((axis[None] * to_camera).sum(-1, keepdim=True) >= 0, 1.0, -1.0).to(means.dtype)
    return axis[None] * sign


def sh_degree_of(n_coeffs: int) -> int:
    degree = int(round(math.sqrt(n_coeffs))) - 1
    if (degree + 1) ** 2 != n_coeffs or degree > 3:
        raise ValueError(f"{n_coeffs} SH coefficients is not (degree + 1)^2 for a degree 0-3")
    return degree


def sh_to_rgb(sh: torch.Tensor, means: torch.Tensor, cameras: Cameras) -> torch.Tensor:
    """``[B, N, 3]`` colours from SH coefficients ``[N, K, 3]`` seen from each camera (3DGS: +0.5, clamped at 0)."""
    degree = sh_degree_of(sh.shape[1])
    result = SH_C0 * sh[None, :, 0]
    if degree > 0:
        dirs = torch.nn.functional.normalize(means[None] - cameras.centers.to(means.dtype)[:, None], dim=-1)
        x, y, z = (d[..., None] for d in dirs.unbind(-1))
        result = result - SH_C1 * y * sh[:, 1] + SH_C1 * z * sh[:, 2] - SH_C1 * x * sh[:, 3]
        if degree > 1:
            xx, yy, zz, xy, yz, xz = x * x, y * y, z * z, x * y, y * z, x * z
            result = (result + SH_C2[0] * xy * sh[:, 4] + SH_C2[1] * yz * sh[:, 5]
                      + SH_C2[2] * (2 * zz - xx - yy) * sh[:, 6] + SH_C2[3] * xz * sh[:, 7]
                      + SH_C2[4] * (xx - yy) * sh[:, 8])
            if degree > 2:
                result = (result + SH_C3[0] * y * (3 * xx - yy) * sh[:, 9] + SH_C3[1] * xy * z * sh[:, 10]
                          + SH_C3[2] * y * (4 * zz - xx - yy) * sh[:, 11]
                          + SH_C3[3] * z * (2 * zz - 3 * xx - 3 * yy) * sh[:, 12]
                          + SH_C3[4] * x * (4 * zz - xx - yy) * sh[:, 13]
                          + SH_C3[5] * z * (xx - yy) * sh[:, 14] + SH_C3[6] * x * (xx - 3 * yy) * sh[:, 15])
    return torch.clamp(result + 0.5, min=0.0).expand(len(cameras), -1, -1)


def rgb_to_sh_dc(rgb: torch.Tensor) -> torch.Tensor:
    """``[N, 3]`` colours -> the degree-0 coefficient that renders them (``f_dc`` in the PLY)."""
    return (rgb - 0.5) / SH_C0
