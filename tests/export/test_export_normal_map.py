"""The tangent-space normal map travels into the GLB (normalTexture + TANGENT) and beside the OBJ (norm, map_Bump)."""

from __future__ import annotations

import io

import numpy as np
import pygltflib
import pytest
import trimesh
from PIL import Image

from export_meshes import assert_glb_valid, open_tube, write_template
from pipeline.export import mesh_source
from pipeline.export.gltf import build_glb, vertex_normals
from pipeline.export.material import material_for
from pipeline.export.mesh_source import MeshSource
from pipeline.export.obj import write_obj
from pipeline.export.stage import run_export
from pipeline.export.validate import validator_available
from pipeline.parse.parser import parse_prompt
from pipeline.stage import JobParams, StageContext
from pipeline.texture.normal_map import vertex_tangents


def _png(image: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG")
    return buffer.getvalue()


def _tube_with_maps():
    vertices, faces, rims = open_tube()
    angle = np.arctan2(vertices[:, 0], vertices[:, 2]) % (2 * np.pi)
    uvs = np.column_stack([angle / (2 * np.pi), (vertices[:, 1] - vertices[:, 1].min()) / np.ptp(vertices[:, 1])])
    colour = np.full((32, 32, 3), (200, 40, 40), np.uint8)
    normal = np.full((32, 32, 3), (128, 128, 255), np.uint8)
    normal[:, :16] = (160, 128, 250)  # tilted towards +u on the left half: a map that is not flat
    return vertices, faces, rims, uvs, _png(colour), _png(normal)


def _accessor_array(gltf: pygltflib.GLTF2, index: int, width: int) -> np.ndarray:
    accessor = gltf.accessors[index]
    view = gltf.bufferViews[accessor.bufferView]
    return np.frombuffer(gltf.binary_blob(), dtype=np.float32, count=accessor.count * width,
                         offset=view.byteOffset).reshape(-1, width)


def test_glb_carries_the_normal_map_and_the_tangents_it_was_baked_in(tmp_path):
    vertices, faces, _, uvs, colour_png, normal_png = _tube_with_maps()
    material = material_for(parse_prompt("a red cotton skirt"))
    data = build_glb(vertices=vertices, faces=faces, material=material, node_extras={}, generator="t", uvs=uvs,
                     texture_png=colour_png, normal_png=normal_png)
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    normal_info = gltf.materials[0].normalTexture
    assert normal_info is not None and normal_info.index is not None
    image = gltf.images[gltf.textures[normal_info.index].source]
    view = gltf.bufferViews[image.bufferView]
    assert gltf.binary_blob()[view.byteOffset:view.byteOffset + view.byteLength] == normal_png
    attributes = gltf.meshes[0].primitives[0].attributes
    tangents = _accessor_array(gltf, attributes.TANGENT, 4)
    expected = vertex_tangents(vertices, faces, uvs, vertex_normals(vertices, faces))
    np.testing.assert_allclose(tangents, expected, atol=1e-6)  # the viewer's frame is the bake's
    assert gltf.materials[0].pbrMetallicRoughness.baseColorTexture.index != normal_info.index
    assert_glb_valid(tmp_path, data)


def test_a_normal_map_needs_uvs():
    vertices, faces, _, _, _, normal_png = _tube_with_maps()
    material = material_for(parse_prompt("a red skirt"))
    with pytest.raises(ValueError):
        build_glb(vertices=vertices, faces=faces, material=material, node_extras={}, generator="t",
                  normal_png=normal_png)


def test_mtl_names_the_normal_map_for_cloth_tools(tmp_path):
    vertices, faces, _, uvs, _, _ = _tube_with_maps()
    material = material_for(parse_prompt("a red skirt"))
    write_obj(tmp_path / "garment.obj", tmp_path / "garment.mtl", vertices, faces, material, uvs=uvs,
              texture_name="garment.png", normal_name="garment_normal.png")
    mtl = (tmp_path / "garment.mtl").read_text().splitlines()
    assert "map_Kd garment.png" in mtl
    assert "norm garment_normal.png" in mtl and "map_Bump garment_normal.png" in mtl
    without = tmp_path / "plain.mtl"
    write_obj(tmp_path / "plain.obj", without, vertices, faces, material, uvs=uvs, texture_name="garment.png")
    assert not any(line.startswith(("norm", "map_Bump")) for line in without.read_text().splitlines())


def test_stage_exports_the_normal_map_beside_both_formats(tmp_path, monkeypatch):
    vertices, faces, rims, uvs, colour_png, normal_png = _tube_with_maps()
    trimesh.Trimesh(vertices, faces, process=False, visual=trimesh.visual.TextureVisuals(uv=uvs)).export(
        tmp_path / "textured.ply")
    write_template(tmp_path, vertices, faces, rims)
    (tmp_path / "textured.openings.json").write_text((tmp_path / "template.openings.json").read_text())
    (tmp_path / "texture.png").write_bytes(colour_png)
    (tmp_path / "texture_normal.png").write_bytes(normal_png)
    sources = (MeshSource("textured.ply", "textured.openings.json", "texture.png", "texture_normal.png"),
               *mesh_source.MESH_SOURCES[1:])
    monkeypatch.setattr(mesh_source, "MESH_SOURCES", sources)
    (tmp_path / "spec.json").write_text(parse_prompt("a skirt").to_json())

    result = run_export(StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt"), stage_name="export"))
    assert result.metrics["normal_mapped"] is True and "garment_normal.png" in result.files
    assert (tmp_path / "garment_normal.png").read_bytes() == normal_png
    assert "norm garment_normal.png" in (tmp_path / "garment.mtl").read_text()
    gltf = pygltflib.GLTF2().load(str(tmp_path / "garment.glb"))
    assert gltf.materials[0].normalTexture is not None
    if validator_available():
        assert result.metrics["gltf_errors"] == 0 and result.metrics["gltf_warnings"] == 0


def test_a_normal_map_without_a_colour_texture_is_left_out(tmp_path):
    vertices, faces, rims, uvs, _, normal_png = _tube_with_maps()
    trimesh.Trimesh(vertices, faces, process=False, visual=trimesh.visual.TextureVisuals(uv=uvs)).export(
        tmp_path / "textured.ply")
    (tmp_path / "texture_normal.png").write_bytes(normal_png)
    garment = mesh_source.load_garment(
        tmp_path, (MeshSource("textured.ply", "textured.openings.json", "texture.png", "texture_normal.png"),))
    assert garment.texture is None and garment.normal_texture is None
