"""garment.glb: one node, one triangle primitive with normals (and UVs), one double-sided PBR material (glTF 2.0)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pipeline.export.material import GarmentMaterial
from pipeline.geometry.normals import vertex_normals as geometry_vertex_normals

_ALIGN = 4  # glTF requires accessor data aligned to its component size; 4 covers float32 and uint32
SHEEN = "KHR_materials_sheen"


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``[V, 3]`` float32 unit vertex normals as glTF stores them (seam copies share theirs)."""
    return geometry_vertex_normals(vertices, faces).astype(np.float32)


def _pad(blob: bytes) -> bytes:
    return blob + b"\x00" * (-len(blob) % _ALIGN)


def build_glb(
    vertices: np.ndarray,
    faces: np.ndarray,
    material: GarmentMaterial,
    node_extras: dict[str, Any],
    generator: str,
    node_name: str = "garment",
    uvs: np.ndarray | None = None,
    texture_png: bytes | None = None,
    normal_png: bytes | None = None,
) -> bytes:
    """GLB bytes for one garment mesh.

    Args:
        vertices: ``[V, 3]`` positions in metres, Y up.
        faces: ``[F, 3]`` triangle vertex indices.
        material: base colour (linear, as glTF's baseColorFactor is), roughness; written double-sided because
            an open garment shows its inside through its openings.
        node_extras: JSON-serialisable data for the node's ``extras`` (the labelled openings).
        generator: ``asset.generator``.
        uvs: optional ``[V, 2]`` texture coordinates, OBJ/xatlas convention (v up, origin bottom-left).
        texture_png: the base-colour texture (PNG bytes, sRGB) those UVs address; both or neither.
        normal_png: optional tangent-space normal map (PNG bytes, linear, OpenGL "green up") in the same UV
            layout; written as ``normalTexture`` with a TANGENT attribute (``vertex_tangents``, the frame the
            texture stage baked it in), so viewers need not derive a tangent space of their own.
    """
    import pygltflib as g

    if (uvs is None) != (texture_png is None):
        raise ValueError("uvs and texture_png come together: a texture needs coordinates and the reverse")
    if normal_png is not None and uvs is None:
        raise ValueError("normal_png needs the uvs (and base-colour texture) it was baked for")
    positions = np.ascontiguousarray(vertices, dtype=np.float32)
    index_type = (np.uint16, g.UNSIGNED_SHORT) if len(positions) < 65535 else (np.uint32, g.UNSIGNED_INT)
    indices = np.ascontiguousarray(faces, dtype=index_type[0]).reshape(-1)

    blob = _BlobBuilder()
    normals = vertex_normals(vertices, faces)
    accessors = [
        g.Accessor(bufferView=blob.add(positions, g.ARRAY_BUFFER), componentType=g.FLOAT, count=len(positions),
                   type=g.VEC3, min=positions.min(axis=0).tolist(), max=positions.max(axis=0).tolist()),
        g.Accessor(bufferView=blob.add(normals, g.ARRAY_BUFFER), componentType=g.FLOAT,
                   count=len(positions), type=g.VEC3),
        g.Accessor(bufferView=blob.add(indices, g.ELEMENT_ARRAY_BUFFER), componentType=index_type[1],
                   count=len(indices), type=g.SCALAR, min=[int(indices.min())], max=[int(indices.max())]),
    ]
    attributes = g.Attributes(POSITION=0, NORMAL=1)
    pbr = g.PbrMetallicRoughness(
        baseColorFactor=[*(float(c) for c in material.base_color_linear), 1.0],
        metallicFactor=float(material.metallic),
        roughnessFactor=float(material.roughness),
    )
    images, textures, samplers = [], [], []
    if uvs is not None and texture_png is not None:
        # glTF puts the UV origin at the image's top-left; OBJ and xatlas at the bottom-left.
        texcoords = np.ascontiguousarray(np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]]), dtype=np.float32)
        accessors.append(g.Accessor(bufferView=blob.add(texcoords, g.ARRAY_BUFFER), componentType=g.FLOAT,
                                    count=len(texcoords), type=g.VEC2))
        attributes.TEXCOORD_0 = len(accessors) - 1
        images.append(g.Image(bufferView=blob.add_bytes(texture_png), mimeType="image/png"))
        samplers.append(g.Sampler(magFilter=g.LINEAR, minFilter=g.LINEAR_MIPMAP_LINEAR))
        textures.append(g.Texture(source=0, sampler=0))
        pbr.baseColorTexture = g.TextureInfo(index=0)
        pbr.baseColorFactor = [1.0, 1.0, 1.0, 1.0]  # the texture carries the colour
    normal_texture = None
    if normal_png is not None:
        from pipeline.texture.normal_map import vertex_tangents

        tangents = vertex_tangents(vertices, faces, uvs, normals)
        accessors.append(g.Accessor(bufferView=blob.add(tangents, g.ARRAY_BUFFER), componentType=g.FLOAT,
                                    count=len(tangents), type=g.VEC4))
        attributes.TANGENT = len(accessors) - 1
        images.append(g.Image(bufferView=blob.add_bytes(normal_png), mimeType="image/png"))
        textures.append(g.Texture(source=len(images) - 1, sampler=0))
        normal_texture = g.NormalMaterialTexture(index=len(textures) - 1)

    material_extensions: dict[str, Any] = {}
    if material.sheen_roughness is not None:
        # The sheen takes the cloth's own colour: velvet glows in its hue at the silhouette, not white.
        material_extensions[SHEEN] = {
            "sheenColorFactor": [float(c) for c in material.base_color_linear],
            "sheenRoughnessFactor": float(material.sheen_roughness),
        }
    gltf = g.GLTF2(
        asset=g.Asset(version="2.0", generator=generator),
        extensionsUsed=list(material_extensions),
        scene=0,
        scenes=[g.Scene(nodes=[0])],
        nodes=[g.Node(mesh=0, name=node_name, extras=node_extras)],
        meshes=[g.Mesh(name=node_name, primitives=[
            g.Primitive(attributes=attributes, indices=2, material=0, mode=g.TRIANGLES)
        ])],
        materials=[g.Material(name=material.name, pbrMetallicRoughness=pbr, doubleSided=True,
                              normalTexture=normal_texture, extensions=material_extensions)],
        images=images,
        samplers=samplers,
        textures=textures,
        buffers=[g.Buffer(byteLength=blob.size)],
        bufferViews=blob.views,
        accessors=accessors,
    )
    gltf.set_binary_blob(blob.data())
    return b"".join(gltf.save_to_bytes())


class _BlobBuilder:
    """The GLB's one binary buffer, built view by view (each 4-byte aligned)."""

    def __init__(self) -> None:
        import pygltflib as g

        self._g = g
        self._chunks: list[bytes] = []
        self.views: list[Any] = []
        self.size = 0

    def add(self, array: np.ndarray, target: int) -> int:
        """Append an array as a bufferView for vertex data or indices; returns the view index."""
        return self._append(np.ascontiguousarray(array).tobytes(), target)

    def add_bytes(self, data: bytes) -> int:
        """Append opaque bytes (an image) as a bufferView with no target; returns the view index."""
        return self._append(data, None)

    def _append(self, data: bytes, target: int | None) -> int:
        self.views.append(self._g.BufferView(buffer=0, byteOffset=self.size, byteLength=len(data), target=target))
        padded = _pad(data)
        self._chunks.append(padded)
        self.size += len(padded)
        return len(self.views) - 1

    def data(self) -> bytes:
        return b"".join(self._chunks)


def write_glb(path: Path, **kwargs: Any) -> int:
    """Write ``build_glb(**kwargs)`` to ``path``; returns the byte count."""
    data = build_glb(**kwargs)
    path.write_bytes(data)
    return len(data)
