"""garment.glb: one node, one triangle primitive with normals, one double-sided PBR material (glTF 2.0)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pipeline.export.material import GarmentMaterial

_ALIGN = 4  # glTF requires accessor data aligned to its component size; 4 covers float32 and uint32


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals ``[V, 3]`` (float32); an unused vertex gets +Y, never a zero vector."""
    v = np.asarray(vertices, dtype=np.float64)
    tri = v[faces]
    face_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 x area: area weighting
    corners = np.asarray(faces, dtype=np.int64).reshape(-1)
    per_corner = np.repeat(face_normals, 3, axis=0)
    # bincount sums per vertex in one pass (np.add.at is several times slower on 50k faces).
    normals = np.stack([np.bincount(corners, weights=per_corner[:, k], minlength=len(v)) for k in range(3)], axis=1)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    unit = np.where(length > 1e-20, normals / np.maximum(length, 1e-20), np.array([0.0, 1.0, 0.0]))
    return unit.astype(np.float32)


def _pad(blob: bytes) -> bytes:
    return blob + b"\x00" * (-len(blob) % _ALIGN)


def build_glb(
    vertices: np.ndarray,
    faces: np.ndarray,
    material: GarmentMaterial,
    node_extras: dict[str, Any],
    generator: str,
    node_name: str = "garment",
) -> bytes:
    """GLB bytes for one garment mesh.

    Args:
        vertices: ``[V, 3]`` positions in metres, Y up.
        faces: ``[F, 3]`` triangle vertex indices.
        material: base colour (linear, as glTF's baseColorFactor is), roughness; written double-sided because
            an open garment shows its inside through its openings.
        node_extras: JSON-serialisable data for the node's ``extras`` (the labelled openings).
        generator: ``asset.generator``.
    """
    import pygltflib as g

    positions = np.ascontiguousarray(vertices, dtype=np.float32)
    normals = vertex_normals(vertices, faces)
    index_type = (np.uint16, g.UNSIGNED_SHORT) if len(positions) < 65535 else (np.uint32, g.UNSIGNED_INT)
    indices = np.ascontiguousarray(faces, dtype=index_type[0]).reshape(-1)

    chunks = [_pad(positions.tobytes()), _pad(normals.tobytes()), _pad(indices.tobytes())]
    offsets = np.cumsum([0] + [len(c) for c in chunks[:-1]]).tolist()
    views = [
        g.BufferView(buffer=0, byteOffset=offsets[0], byteLength=positions.nbytes, target=g.ARRAY_BUFFER),
        g.BufferView(buffer=0, byteOffset=offsets[1], byteLength=normals.nbytes, target=g.ARRAY_BUFFER),
        g.BufferView(buffer=0, byteOffset=offsets[2], byteLength=indices.nbytes, target=g.ELEMENT_ARRAY_BUFFER),
    ]
    accessors = [
        g.Accessor(bufferView=0, componentType=g.FLOAT, count=len(positions), type=g.VEC3,
                   min=positions.min(axis=0).tolist(), max=positions.max(axis=0).tolist()),
        g.Accessor(bufferView=1, componentType=g.FLOAT, count=len(normals), type=g.VEC3),
        g.Accessor(bufferView=2, componentType=index_type[1], count=len(indices), type=g.SCALAR,
                   min=[int(indices.min())], max=[int(indices.max())]),
    ]
    pbr = g.PbrMetallicRoughness(
        baseColorFactor=[*(float(c) for c in material.base_color_linear), 1.0],
        metallicFactor=float(material.metallic),
        roughnessFactor=float(material.roughness),
    )
    gltf = g.GLTF2(
        asset=g.Asset(version="2.0", generator=generator),
        scene=0,
        scenes=[g.Scene(nodes=[0])],
        nodes=[g.Node(mesh=0, name=node_name, extras=node_extras)],
        meshes=[g.Mesh(name=node_name, primitives=[
            g.Primitive(attributes=g.Attributes(POSITION=0, NORMAL=1), indices=2, material=0, mode=g.TRIANGLES)
        ])],
        materials=[g.Material(name=material.name, pbrMetallicRoughness=pbr, doubleSided=True)],
        buffers=[g.Buffer(byteLength=sum(len(c) for c in chunks))],
        bufferViews=views,
        accessors=accessors,
    )
    gltf.set_binary_blob(b"".join(chunks))
    return b"".join(gltf.save_to_bytes())


def write_glb(path: Path, **kwargs: Any) -> int:
    """Write ``build_glb(**kwargs)`` to ``path``; returns the byte count."""
    data = build_glb(**kwargs)
    path.write_bytes(data)
    return len(data)
