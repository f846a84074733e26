"""Dense pure-torch twin of the numba z-buffer: every pixel tested against every triangle (small scenes only)."""

from __future__ import annotations

import torch


def zbuffer_faces_reference(
    verts_clip: torch.Tensor,
    faces: torch.Tensor,
    height: int,
    width: int,
    window: tuple[int, int, int, int] | None = None,
) -> torch.Tensor:
    """``[B, H, W]`` int64 nearest covering triangle per pixel centre, -1 for none; same rules as the kernel.

    ``window = (row0, col0, rows, cols)`` restricts it to that block of the ``height x width`` image (the output
    is then ``[B, rows, cols]``). Memory is ``B * pixels * F``: meant for tests and small blocks.
    """
    row0, col0, rows, cols = (0, 0, height, width) if window is None else window
    clip = verts_clip.detach().double()
    w = clip[..., 3]
    valid = (w > 1e-8) & (clip[..., 2] >= -w)
    safe_w = torch.where(valid, w, torch.ones_like(w))
    sx = (clip[..., 0] / safe_w + 1.0) * (0.5 * width)
    sy = (clip[..., 1] / safe_w + 1.0) * (0.5 * height)
    sz = clip[..., 2] / safe_w
    faces = faces.long()
    x = sx[:, faces]  # [B, F, 3]
    y = sy[:, faces]
    z = sz[:, faces]
    face_ok = valid[:, faces].all(-1)  # [B, F]
    px = (torch.arange(col0, col0 + cols, dtype=torch.float64) + 0.5).view(1, 1, cols, 1)
    py = (torch.arange(row0, row0 + rows, dtype=torch.float64) + 0.5).view(1, rows, 1, 1)

    def corner(t: torch.Tensor, k: int) -> torch.Tensor:
        return t[:, :, k].reshape(t.shape[0], 1, 1, -1)

    x0, x1, x2 = (corner(x, k) for k in range(3))
    y0, y1, y2 = (corner(y, k) for k in range(3))
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    good_area = area.abs() >= 1e-12
    safe_area = torch.where(good_area, area, torch.ones_like(area))
    l0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / safe_area
    l1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / safe_area
    l2 = 1.0 - l0 - l1
    depth = l0 * corner(z, 0) + l1 * corner(z, 1) + l2 * corner(z, 2)
    inside = (l0 >= 0) & (l1 >= 0) & (l2 >= 0) & good_area & face_ok[:, None, None, :]
    inside &= (depth >= -1.0) & (depth <= 1.0)
    depth = torch.where(inside, depth, torch.full_like(depth, float("inf")))
    nearest_depth, nearest = depth.min(dim=-1)
    return torch.where(torch.isfinite(nearest_depth), nearest, torch.full_like(nearest, -1))
