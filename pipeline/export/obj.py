"""garment.obj + garment.mtl, the pair garment CAD tools (Marvelous Designer, CLO) and DCC tools import.

Written by hand because the format is a few lines and the details matter to those importers: one ``v`` and one
``vn`` per welded vertex in the same order (so ``f a/t/a`` pairs them), 1-based indices, ``mtllib`` before
``usemtl``. A textured mesh arrives split along its UV seams; OBJ indexes ``vt`` apart from ``v``, so the file keeps
the positions welded and only the UVs split: a cloth tool then imports one sheet, not panels cut at the seams.
MTL prescribes no colour encoding; ``Kd`` is written gamma-encoded sRGB, which is how most readers (three.js,
obj2gltf, Preview, the CAD tools' colour pickers) read it, not linear as Blender's own exporter writes it.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from pipeline.export.gltf import vertex_normals
from pipeline.export.material import GarmentMaterial
from pipeline.geometry.weld import weld_index


def mtl_text(material: GarmentMaterial, texture_name: str | None = None, normal_name: str | None = None) -> str:
    """The MTL file for one matte cloth material (plus the PBR roughness extension ``Pr`` readers may use).

    With ``texture_name`` the colour comes from that image (``map_Kd``) and ``Kd`` is white, so tools that
    multiply the two show the texture as baked. ``normal_name`` is a tangent-space normal map (OpenGL "green
    up"), named twice because readers disagree: ``norm`` is the PBR extension's normal map (Blender,
    tinyobjloader), ``map_Bump`` is where cloth and DCC tools (Marvelous Designer, CLO, Blender) look for one.
    A reader that takes ``map_Bump`` as a height map (three.js's MTLLoader) shades it wrongly; the GLB,
    which says what the image is, is the file for those.
    """
    r, g, b = (1.0, 1.0, 1.0) if texture_name else material.base_color_srgb
    # A rough cloth has a faint, broad highlight: Phong exponent falls as roughness rises.
    shininess = max(1.0, (1.0 - material.roughness) * 200.0)
    lines = [
        "# GarmentDreamer material",
        f"newmtl {material.name}",
        "Ka 0.000000 0.000000 0.000000",
        f"Kd {r:.6f} {g:.6f} {b:.6f}",
        "Ks 0.040000 0.040000 0.040000",
        f"Ns {shininess:.3f}",
        "d 1.000000",
        "illum 2",
        f"Pr {material.roughness:.6f}",
        f"Pm {material.metallic:.6f}",
    ]
    if texture_name:
        lines.append(f"map_Kd {texture_name}")
    if normal_name:
        lines += [f"norm {normal_name}", f"map_Bump {normal_name}"]
    return "\n".join(lines) + "\n"


def obj_text(vertices: np.ndarray, faces: np.ndarray, material: GarmentMaterial, mtl_name: str,
             object_name: str = "garment", uvs: np.ndarray | None = None) -> str:
    """The OBJ file: ``[V, 3]`` positions (metres, Y up) and ``[V, 2]`` UVs per (possibly seam-split) vertex,
    ``[F, 3]`` triangles. Positions and normals are written welded; ``vt`` keeps one entry per input vertex."""
    first, inverse = weld_index(vertices)
    welded = np.asarray(vertices, dtype=np.float64)[first]
    corner_v = inverse[np.asarray(faces, dtype=np.int64)] + 1
    normals = vertex_normals(vertices, faces)[first]
    out = io.StringIO()
    out.write(f"# GarmentDreamer garment: {len(welded)} vertices, {len(faces)} triangles, metres, Y up\n")
    out.write(f"mtllib {mtl_name}\no {object_name}\n")
    np.savetxt(out, welded, fmt="v %.6f %.6f %.6f")
    if uvs is not None:
        np.savetxt(out, np.asarray(uvs, dtype=np.float64), fmt="vt %.6f %.6f")
    np.savetxt(out, normals.astype(np.float64), fmt="vn %.6f %.6f %.6f")
    out.write(f"usemtl {material.name}\ns 1\n")
    if uvs is None:
        np.savetxt(out, np.repeat(corner_v, 2, axis=1), fmt="f %d//%d %d//%d %d//%d")
    else:
        corner_t = np.asarray(faces, dtype=np.int64) + 1
        triples = np.stack([corner_v, corner_t, corner_v], axis=2).reshape(len(faces), 9)
        np.savetxt(out, triples, fmt="f %d/%d/%d %d/%d/%d %d/%d/%d")
    return out.getvalue()


def write_obj(obj_path: Path, mtl_path: Path, vertices: np.ndarray, faces: np.ndarray,
              material: GarmentMaterial, uvs: np.ndarray | None = None, texture_name: str | None = None,
              normal_name: str | None = None) -> tuple[int, int]:
    """Write the OBJ and its MTL side by side (the texture images, if any, are the caller's to write beside
    them); returns their byte counts."""
    if (uvs is None) != (texture_name is None):
        raise ValueError("uvs and texture_name come together")
    if normal_name is not None and uvs is None:
        raise ValueError("normal_name needs the uvs it was baked for")
    obj_bytes = obj_text(vertices, faces, material, mtl_path.name, uvs=uvs).encode("ascii")
    mtl_bytes = mtl_text(material, texture_name, normal_name).encode("ascii")
    obj_path.write_bytes(obj_bytes)
    mtl_path.write_bytes(mtl_bytes)
    return len(obj_bytes), len(mtl_bytes)
