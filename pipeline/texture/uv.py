"""UV charts by xatlas (paper §3.4): the mesh split along chart seams, one (u, v) per split vertex."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import InvalidInput


@dataclass(frozen=True)
class UVMesh:
    """The garment with its vertices split where charts meet.

    Attributes:
        vertices_m: ``[V', 3]`` float64 positions (copies of the welded mesh's vertices).
        faces: ``[F, 3]`` int64 triangles, in the welded mesh's face order.
        uvs: ``[V', 2]`` float64 in [0, 1], v up (origin bottom-left, the export's convention).
        source_vertex: ``[V']`` int64 welded vertex each split vertex copies.
        charts: number of charts.
        utilization: share of the atlas the charts cover.
    """

    vertices_m: np.ndarray
    faces: np.ndarray
    uvs: np.ndarray
    source_vertex: np.ndarray
    charts: int
    utilization: float


def unwrap(vertices_m: np.ndarray, faces: np.ndarray, texture_size_px: int, padding_px: int) -> UVMesh:
    """Charts and packing for a square ``texture_size_px`` atlas with ``padding_px`` texels between charts."""
    import xatlas

    if vertices_m.ndim != 2 or vertices_m.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3 or not len(faces):
        raise InvalidInput(f"mesh: expected vertices [V, 3] and faces [F, 3], got {list(vertices_m.shape)} and "
                           f"{list(faces.shape)}", field="mesh")
    if texture_size_px < 16:
        raise InvalidInput(f"texture_size_px: expected at least 16, got {texture_size_px}", field="texture_size_px")
    atlas = xatlas.Atlas()
    atlas.add_mesh(np.ascontiguousarray(vertices_m, dtype=np.float32), np.ascontiguousarray(faces, dtype=np.uint32))
    pack = xatlas.PackOptions()
    pack.resolution = int(texture_size_px)
    pack.padding = int(padding_px)
    pack.bilinear = True
    atlas.generate(xatlas.ChartOptions(), pack)
    source_vertex, split_faces, uvs = atlas[0]
    source_vertex = source_vertex.astype(np.int64)
    return UVMesh(
        vertices_m=np.asarray(vertices_m, dtype=np.float64)[source_vertex],
        faces=split_faces.astype(np.int64),
        uvs=uvs.astype(np.float64),
        source_vertex=source_vertex,
        charts=int(atlas.chart_count),
        utilization=float(np.mean(atlas.utilization)),
    )


def split_openings(openings: dict[str, np.ndarray], source_vertex: np.ndarray) -> dict[str, np.ndarray]:
    """Opening loops re-indexed into the split mesh (the first copy of each welded vertex)."""
    first_copy = np.full(int(source_vertex.max()) + 1, -1, dtype=np.int64)
    order = np.arange(len(source_vertex))[::-1]  # assigning in reverse leaves the first copy in place
    first_copy[source_vertex[order]] = order
    return {label: first_copy[loop] for label, loop in openings.items()}
