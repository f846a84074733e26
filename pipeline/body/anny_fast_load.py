"""A vectorised reader for anny's blend-shape files, installed in place of anny's own line-by-line one.

anny builds its model once per cache folder from 1,136 gzipped text files of vertex offsets, parsing each line in
Python and assigning it with one ``torch.as_tensor`` call (6.9 million calls): about 3 minutes on 2 quiet cores,
17 minutes on a loaded one, on every new machine and every CI run. The same numbers parsed by numpy in one call
per file give the same tensors (both parse the decimal text to the nearest double; the last line wins for a
repeated vertex id, as in anny's loop), and anny then caches its model data as before.
"""

from __future__ import annotations

import gzip
import warnings

import numpy as np

_INSTALLED = False
ANNY_LOADER = None
"""anny's own loader, kept when ``install`` replaces it (the tests compare the two)."""


def read_blend_shape(filename, vertices_count: int, world_transformation, dtype):
    """anny's ``load_blend_shape``: ``[vertices_count, 3]`` offsets in anny's world frame."""
    import torch

    with gzip.open(filename, "rt") as archive, warnings.catch_warnings():
        # a few of anny's targets are empty files (no offsets): a zero blend shape, not something to warn about
        warnings.filterwarnings("ignore", message="loadtxt: input contained no data", category=UserWarning)
        rows = np.loadtxt(archive, dtype=np.float64, ndmin=2)
    blend_shape = torch.zeros((vertices_count, 3), dtype=dtype)
    if len(rows):
        if rows.shape[1] != 4:
            raise ValueError(f"{filename}: expected 'id dx dy dz' lines, got {rows.shape[1]} columns")
        ids = rows[:, 0].astype(np.int64)
        if ids.min() < 0 or ids.max() >= vertices_count or not np.all(ids == rows[:, 0]):
            raise ValueError(f"{filename}: vertex ids outside 0..{vertices_count - 1}")
        # keep the last line of a repeated id, as anny's loop does
        _, last = np.unique(ids[::-1], return_index=True)
        keep = len(ids) - 1 - last
        blend_shape[torch.from_numpy(ids[keep])] = torch.as_tensor(rows[keep, 1:], dtype=dtype)
    return world_transformation.apply(blend_shape)


def install() -> None:
    """Use ``read_blend_shape`` for anny's model build in this process (idempotent)."""
    global _INSTALLED, ANNY_LOADER
    if _INSTALLED:
        return
    from anny.models import full_model

    if not hasattr(full_model, "load_blend_shape"):
        return  # another anny release: leave its loader alone
    ANNY_LOADER = full_model.load_blend_shape
    full_model.load_blend_shape = read_blend_shape
    _INSTALLED = True
