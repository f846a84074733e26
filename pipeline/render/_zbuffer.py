"""Numba z-buffer: which triangle covers each pixel centre (the non-differentiable half of rasterization)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def zbuffer_faces(
    screen_xy: np.ndarray, ndc_z: np.ndarray, valid: np.ndarray, faces: np.ndarray, face_id: np.ndarray,
    view_start: int, view_stop: int,
) -> None:
    """Nearest triangle per pixel centre, two-sided, for views ``[view_start, view_stop)``.

    Args:
        screen_xy: ``[B, V, 2]`` float32 vertex positions in pixels (x right, y = image row direction).
        ndc_z: ``[B, V]`` float32 NDC depth in [-1, 1] (linear in screen space, smaller is nearer).
        valid: ``[B, V]`` bool, False for vertices behind the near plane (their triangles are dropped).
        faces: ``[F, 3]`` int32 vertex indices.
        face_id: ``[B, H, W]`` int32 output, filled with -1 by the caller; gets the face index per pixel.
    """
    n_faces = faces.shape[0]
    height, width = face_id.shape[1], face_id.shape[2]
    for b in range(view_start, view_stop):
        zbuf = np.full((height, width), np.inf, dtype=np.float32)
        for f in range(n_faces):
            i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
            if not (valid[b, i0] and valid[b, i1] and valid[b, i2]):
                continue
            x0, y0 = screen_xy[b, i0, 0], screen_xy[b, i0, 1]
            x1, y1 = screen_xy[b, i1, 0], screen_xy[b, i1, 1]
            x2, y2 = screen_xy[b, i2, 0], screen_xy[b, i2, 1]
            area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
            if abs(area) < 1e-12:
                continue
            inv_area = 1.0 / area
            # Pixel j's centre is j + 0.5: cover centres inside the bounding box.
            col0 = max(int(np.ceil(min(x0, x1, x2) - 0.5)), 0)
            col1 = min(int(np.floor(max(x0, x1, x2) - 0.5)), width - 1)
            row0 = max(int(np.ceil(min(y0, y1, y2) - 0.5)), 0)
            row1 = min(int(np.floor(max(y0, y1, y2) - 0.5)), height - 1)
            if col0 > col1 or row0 > row1:
                continue
            z0, z1, z2 = ndc_z[b, i0], ndc_z[b, i1], ndc_z[b, i2]
            for row in range(row0, row1 + 1):
                py = row + 0.5
                for col in range(col0, col1 + 1):
                    px = col + 0.5
                    l0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) * inv_area
                    l1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) * inv_area
                    l2 = 1.0 - l0 - l1
                    if l0 < 0.0 or l1 < 0.0 or l2 < 0.0:
                        continue
                    z = l0 * z0 + l1 * z1 + l2 * z2
                    if z < -1.0 or z > 1.0 or z >= zbuf[row, col]:
                        continue
                    zbuf[row, col] = z
                    face_id[b, row, col] = f
