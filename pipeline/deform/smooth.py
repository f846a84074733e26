"""The reference's output step: Taubin smoothing of the fine mesh, openings kept (Taubin 1995, "A signal
processing approach to fair surface design").

The fine stage's per-view gradients leave pixel-scale noise on the surface, which costs normal consistency; a
Taubin pass (a shrinking Laplacian step ``lambda`` then an inflating one ``mu``, ``|mu| > lambda``) is a low-pass
filter that removes it without the shrinkage plain Laplacian smoothing has. Opening vertices average along their
own loop only (the regulariser's operator), so a rim is smoothed as a curve and is not pulled into the garment.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from pipeline.deform.regularizers import laplacian_matrix
from pipeline.deform.topology import build_topology


def taubin_smooth(
    verts: np.ndarray, faces: np.ndarray, iterations: int, lam: float = 0.5, mu: float = -0.53
) -> np.ndarray:
    """``iterations`` Taubin passes over ``verts`` ``[V, 3]`` of ``faces`` ``[F, 3]``; returns new ``[V, 3]``.

    Args:
        verts: positions (any units); connectivity is unchanged, so opening loops keep their indices.
        faces: triangles.
        iterations: lambda/mu pairs; 0 returns a copy.
        lam: the smoothing factor, in (0, 1).
        mu: the inflating factor, negative with ``|mu| > lam`` (pass band ``1/lam + 1/mu`` ~ 0.1 by default).
    """
    if not 0.0 < lam < 1.0 or not mu < -lam:
        raise ValueError(f"taubin: expected 0 < lam < 1 and mu < -lam, got lam={lam}, mu={mu}")
    out = np.array(verts, dtype=np.float64)
    if iterations <= 0:
        return out
    lap = laplacian_matrix(out, build_topology(faces, len(out)), "uniform")
    index = lap.indices().numpy()
    operator = sp.csr_matrix((lap.values().numpy(), (index[0], index[1])), shape=tuple(lap.shape))
    for _ in range(iterations):
        out = out - lam * (operator @ out)
        out = out - mu * (operator @ out)
    return out
