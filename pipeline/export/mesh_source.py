"""Which garment mesh to export: the most refined one a stage has written, with its labelled openings."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import InvalidInput, MissingArtifact


@dataclass(frozen=True)
class MeshSource:
    """One stage's garment mesh file, the JSON file that labels its openings, and its base-colour texture."""

    mesh_file: str
    openings_file: str
    texture_file: str | None = None
    """A PNG the mesh's per-vertex UVs (PLY ``s``/``t``, v up) address; used when both are present."""
    normal_file: str | None = None
    """A tangent-space normal map in the same UV layout; used when it and the base-colour texture are there."""


MESH_SOURCES: tuple[MeshSource, ...] = (
    MeshSource("textured.ply", "textured.openings.json", "texture.png", "texture_normal.png"),  # the texture stage's
    MeshSource("fine.ply", "fine.openings.json"),
    MeshSource("coarse.ply", "coarse.openings.json"),
    MeshSource("template.ply", "template.openings.json"),
)
"""Most refined first. A stage that writes a better garment mesh adds its line at the top; a textured mesh
names its PNG too (``MeshSource("textured.ply", "textured.openings.json", "texture.png")``) and its PLY carries
per-vertex UVs, and the exports then embed the texture."""


@dataclass(frozen=True)
class GarmentMesh:
    """A garment mesh as exported: metres, Y up.

    Attributes:
        vertices: ``[V, 3]`` float64 positions.
        faces: ``[F, 3]`` int64 triangles.
        openings: label -> ordered vertex indices of that boundary loop.
        source: the file it was read from.
        uvs: ``[V, 2]`` texture coordinates (v up, origin bottom-left) or None.
        texture: path of the base-colour PNG the UVs address, or None.
        normal_texture: path of the tangent-space normal map in the same UVs, or None.
    """

    vertices: np.ndarray
    faces: np.ndarray
    openings: dict[str, np.ndarray]
    source: str
    uvs: np.ndarray | None = None
    texture: Path | None = None
    normal_texture: Path | None = None


def choose_source(workdir: Path, sources: tuple[MeshSource, ...] | None = None) -> MeshSource:
    """The first of ``sources`` (default ``MESH_SOURCES``) whose mesh file exists in ``workdir``."""
    sources = MESH_SOURCES if sources is None else sources
    for source in sources:
        if (workdir / source.mesh_file).is_file():
            return source
    names = ", ".join(s.mesh_file for s in sources)
    raise MissingArtifact(f"export needs a garment mesh ({names}); no earlier stage wrote one")


def load_garment(workdir: Path, sources: tuple[MeshSource, ...] | None = None) -> GarmentMesh:
    """The most refined garment mesh in ``workdir`` with its openings (boundary loops named when unlabelled)
    and, when its source has one, its texture."""
    import trimesh

    source = choose_source(workdir, sources)
    # process=False keeps vertex order, which the openings file indexes.
    mesh = trimesh.load(workdir / source.mesh_file, process=False, force="mesh")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if len(faces) == 0:
        raise InvalidInput(f"{source.mesh_file}: expected triangles, found none", field=source.mesh_file)
    openings_path = workdir / source.openings_file
    if openings_path.is_file():
        openings = read_openings(openings_path, len(vertices))
    else:
        openings = {f"opening_{i + 1}": loop for i, loop in enumerate(boundary_loops(faces))}
    uvs, texture = _texture_of(mesh, workdir, source)
    normal_texture = None
    if texture is not None and source.normal_file is not None and (workdir / source.normal_file).is_file():
        normal_texture = workdir / source.normal_file
    return GarmentMesh(
        vertices=vertices, faces=faces, openings=openings, source=source.mesh_file, uvs=uvs, texture=texture,
        normal_texture=normal_texture,
    )


def _texture_of(mesh, workdir: Path, source: MeshSource) -> tuple[np.ndarray | None, Path | None]:
    """The mesh's UVs and texture path when the source names a texture and both are there."""
    if source.texture_file is None or not (workdir / source.texture_file).is_file():
        return None, None
    uv = getattr(mesh.visual, "uv", None)
    if uv is None:
        raise InvalidInput(
            f"{source.mesh_file}: {source.texture_file} is there but the mesh has no texture coordinates",
            field=source.mesh_file,
        )
    uv = np.asarray(uv, dtype=np.float64)
    if uv.shape != (len(mesh.vertices), 2) or not np.all(np.isfinite(uv)):
        raise InvalidInput(f"{source.mesh_file}: expected one finite (u, v) per vertex", field=source.mesh_file)
    return uv, workdir / source.texture_file


def read_openings(path: Path, vertex_count: int) -> dict[str, np.ndarray]:
    """Openings from JSON: ``{label: [indices]}``, or under an ``openings`` key as that mapping or as a list of
    ``{label, vertices}`` records. Indices must address the mesh's ``vertex_count`` vertices."""
    data = json.loads(path.read_text(encoding="utf-8"))
    raw = data.get("openings", data) if isinstance(data, dict) else data
    if isinstance(raw, dict):
        items = list(raw.items())
    elif isinstance(raw, list):
        items = [(_record_label(r, i), _record_indices(r)) for i, r in enumerate(raw)]
    else:
        raise InvalidInput(f"{path.name}: expected openings as a mapping or a list", field=path.name)
    openings: dict[str, np.ndarray] = {}
    for label, indices in items:
        if isinstance(indices, dict):
            indices = _record_indices(indices)
        loop = np.asarray(indices, dtype=np.int64).reshape(-1)
        if loop.size < 3 or loop.min() < 0 or loop.max() >= vertex_count:
            raise InvalidInput(
                f"{path.name}: opening {label!r} needs at least 3 vertex indices in [0, {vertex_count})",
                field=path.name,
            )
        openings[str(label)] = loop
    return openings


def _record_label(record: object, i: int) -> str:
    if isinstance(record, dict):
        return str(record.get("label") or record.get("name") or f"opening_{i + 1}")
    return f"opening_{i + 1}"


def _record_indices(record: object) -> object:
    if isinstance(record, dict):
        for key in ("vertices", "vertex_ids", "indices", "loop"):
            if key in record:
                return record[key]
        return []
    return record


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Ordered vertex loops along the edges that only one triangle uses (the garment's openings)."""
    import trimesh

    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    boundary = edges[trimesh.grouping.group_rows(edges, require_count=1)]
    if len(boundary) == 0:
        return []
    graph: dict[int, list[int]] = {}
    for a, b in boundary:
        graph.setdefault(int(a), []).append(int(b))
        graph.setdefault(int(b), []).append(int(a))
    loops: list[np.ndarray] = []
    seen: set[int] = set()
    for start in sorted(graph):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        previous, current = -1, start
        while True:
            nxt = next((n for n in graph[current] if n != previous and n not in seen), None)
            if nxt is None:
                break
            loop.append(nxt)
            seen.add(nxt)
            previous, current = current, nxt
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops
