"""Textured garments: UVs and the base-colour PNG travel into the GLB, the OBJ/MTL and the preview."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pygltflib
import pytest
import trimesh
from PIL import Image

from export_meshes import assert_glb_valid, open_tube, write_template
from pipeline.errors import InvalidInput
from pipeline.export import mesh_source
from pipeline.export.gltf import build_glb
from pipeline.export.material import material_for
from pipeline.export.mesh_source import MeshSource, load_garment
from pipeline.export.obj import write_obj
from pipeline.export.preview import render_preview
from pipeline.export.stage import run_export
from pipeline.export.validate import validator_available
from pipeline.parse.parser import parse_prompt
from pipeline.stage import JobParams, StageContext

RED, BLUE = (220, 30, 30), (30, 30, 220)


def _textured_tube():
    """The test tube with u around it and v up it, and a texture red on its lower half, blue on its upper."""
    vertices, faces, rims = open_tube()
    angle = np.arctan2(vertices[:, 0], vertices[:, 2]) % (2 * np.pi)
    heights = vertices[:, 1]
    uvs = np.column_stack([angle / (2 * np.pi), (heights - heights.min()) / np.ptp(heights)])
    image = np.zeros((64, 64, 3), dtype=np.uint8)
    image[:32] = BLUE  # image rows run downwards: the top half of the picture is v > 0.5
    image[32:] = RED
    buffer = io.BytesIO()
    Image.fromarray(image).save(buffer, format="PNG")
    return vertices, faces, rims, uvs, image, buffer.getvalue()


def test_glb_embeds_the_texture_and_flips_v_to_gltf(tmp_path):
    vertices, faces, _, uvs, _, png = _textured_tube()
    material = material_for(parse_prompt("a red cotton skirt"))
    data = build_glb(vertices=vertices, faces=faces, material=material, node_extras={}, generator="t",
                     uvs=uvs, texture_png=png)
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    pbr = gltf.materials[0].pbrMetallicRoughness
    assert pbr.baseColorTexture.index == 0 and pbr.baseColorFactor == [1.0, 1.0, 1.0, 1.0]
    view = gltf.bufferViews[gltf.images[0].bufferView]
    blob = gltf.binary_blob()
    assert blob[view.byteOffset:view.byteOffset + view.byteLength] == png
    accessor = gltf.accessors[gltf.meshes[0].primitives[0].attributes.TEXCOORD_0]
    view = gltf.bufferViews[accessor.bufferView]
    texcoords = np.frombuffer(blob, dtype=np.float32, count=accessor.count * 2, offset=view.byteOffset)
    assert np.allclose(texcoords.reshape(-1, 2), np.column_stack([uvs[:, 0], 1 - uvs[:, 1]]), atol=1e-6)
    # An independent reader undoes the flip: trimesh gives back the OBJ-convention UVs.
    mesh = trimesh.load(io.BytesIO(data), file_type="glb", process=False)
    mesh = mesh.to_geometry() if hasattr(mesh, "to_geometry") else mesh.dump(concatenate=True)
    assert np.allclose(mesh.visual.uv, uvs, atol=1e-6)
    assert_glb_valid(tmp_path, data)


def test_uvs_and_texture_come_together():
    vertices, faces, _, uvs, _, _ = _textured_tube()
    material = material_for(parse_prompt("a red skirt"))
    with pytest.raises(ValueError):
        build_glb(vertices=vertices, faces=faces, material=material, node_extras={}, generator="t", uvs=uvs)


def test_obj_carries_uvs_and_the_mtl_names_the_texture(tmp_path):
    vertices, faces, _, uvs, _, png = _textured_tube()
    (tmp_path / "garment.png").write_bytes(png)
    material = material_for(parse_prompt("a red skirt"))
    write_obj(tmp_path / "garment.obj", tmp_path / "garment.mtl", vertices, faces, material, uvs=uvs,
              texture_name="garment.png")
    lines = (tmp_path / "garment.obj").read_text().splitlines()
    assert sum(line.startswith("vt ") for line in lines) == len(vertices)
    a, b, c = faces[0] + 1
    assert next(line for line in lines if line.startswith("f ")) == f"f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}"
    mtl = (tmp_path / "garment.mtl").read_text().splitlines()
    assert "map_Kd garment.png" in mtl and "Kd 1.000000 1.000000 1.000000" in mtl
    mesh = trimesh.load(tmp_path / "garment.obj", process=False, force="mesh")
    assert len(mesh.vertices) == len(vertices) and len(mesh.faces) == len(faces)
    assert np.allclose(mesh.visual.uv, uvs, atol=1e-6)
    assert mesh.visual.material.image is not None  # trimesh found the PNG through map_Kd


def test_preview_samples_the_texture_the_right_way_up():
    vertices, faces, _, uvs, image, _ = _textured_tube()
    preview = render_preview(vertices, faces, (0.5, 0.5, 0.5), size_px=96, garment_uvs=uvs, garment_texture=image)
    rows, cols = np.nonzero(preview.garment_coverage == 1.0)
    rgb = preview.rgb[rows, cols].astype(int)
    middle = 0.5 * (rows.min() + rows.max())
    upper, lower = rgb[rows < middle - 8], rgb[rows > middle + 8]
    assert (upper[:, 2] > upper[:, 0] + 40).mean() > 0.95  # blue on top (v up)
    assert (lower[:, 0] > lower[:, 2] + 40).mean() > 0.95  # red below


def test_stage_exports_a_textured_mesh(tmp_path, monkeypatch):
    vertices, faces, rims, uvs, _, png = _textured_tube()
    mesh = trimesh.Trimesh(vertices, faces, process=False, visual=trimesh.visual.TextureVisuals(uv=uvs))
    mesh.export(tmp_path / "textured.ply")
    write_template(tmp_path, vertices, faces, rims)  # a less refined mesh beside it, to be passed over
    (tmp_path / "textured.openings.json").write_text((tmp_path / "template.openings.json").read_text())
    (tmp_path / "texture.png").write_bytes(png)
    sources = (MeshSource("textured.ply", "textured.openings.json", "texture.png"), *mesh_source.MESH_SOURCES)
    monkeypatch.setattr(mesh_source, "MESH_SOURCES", sources)
    (tmp_path / "spec.json").write_text(parse_prompt("a skirt").to_json())

    result = run_export(StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt"), stage_name="export"))
    assert "garment.png" in result.files and result.metrics["textured"] is True
    assert result.metrics["source"] == "textured.ply"
    assert (tmp_path / "garment.png").read_bytes() == png
    if validator_available():
        assert result.metrics["gltf_errors"] == 0 and result.metrics["gltf_warnings"] == 0
    # the OBJ zip carries the texture the MTL names; unzipped elsewhere, trimesh finds it by that name
    assert "garment_obj.zip" in result.files
    with zipfile.ZipFile(tmp_path / "garment_obj.zip") as archive:
        assert archive.namelist() == ["garment.obj", "garment.mtl", "garment.png"]
        assert archive.read("garment.png") == png
        archive.extractall(tmp_path / "unzipped")
    loaded = trimesh.load(tmp_path / "unzipped" / "garment.obj", force="mesh", process=False)
    assert len(loaded.faces) == len(faces)
    assert np.asarray(loaded.visual.material.image.convert("RGB")).tolist() == \
        np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).tolist()


def test_a_texture_without_uvs_is_refused(tmp_path):
    vertices, faces, rims, _, _, png = _textured_tube()
    write_template(tmp_path, vertices, faces, rims)
    (tmp_path / "texture.png").write_bytes(png)
    with pytest.raises(InvalidInput) as info:
        load_garment(tmp_path, (MeshSource("template.ply", "template.openings.json", "texture.png"),))
    assert "texture coordinates" in info.value.message


def _split_along_seam(vertices, faces, uvs):
    """The tube as a UV unwrap delivers it: vertices on the u = 0 seam duplicated for the faces that wrap round."""
    wrapping = np.ptp(uvs[faces, 0], axis=1) > 0.5
    on_seam = np.unique(faces[wrapping][uvs[faces[wrapping], 0] < 0.25])
    copies = {int(i): len(vertices) + k for k, i in enumerate(on_seam)}
    split_faces = faces.copy()
    for f in np.nonzero(wrapping)[0]:
        split_faces[f] = [copies.get(int(i), int(i)) if uvs[i, 0] < 0.25 else int(i) for i in faces[f]]
    split_uvs = np.vstack([uvs, np.column_stack([np.ones(len(on_seam)), uvs[on_seam, 1]])])
    return np.vstack([vertices, vertices[on_seam]]), split_faces, split_uvs


def test_obj_of_a_seam_split_mesh_is_one_welded_sheet(tmp_path):
    from pipeline.geometry import boundary_loops

    vertices, faces, _, uvs, _, png = _textured_tube()
    split_v, split_f, split_uv = _split_along_seam(vertices, faces, uvs)
    assert len(boundary_loops(split_f)) == 1  # split: the seam opens the tube into one long loop
    material = material_for(parse_prompt("a red skirt"))
    write_obj(tmp_path / "garment.obj", tmp_path / "garment.mtl", split_v, split_f, material, uvs=split_uv,
              texture_name="garment.png")
    lines = (tmp_path / "garment.obj").read_text().splitlines()
    assert sum(line.startswith("v ") for line in lines) == len(vertices)
    assert sum(line.startswith("vn ") for line in lines) == len(vertices)
    assert sum(line.startswith("vt ") for line in lines) == len(split_v)
    face_v = np.array([[int(c.split("/")[0]) - 1 for c in line.split()[1:]] for line in lines if line.startswith("f ")])
    assert len(boundary_loops(face_v)) == 2  # welded again: the two rims, no seam
    face_t = np.array([[int(c.split("/")[1]) - 1 for c in line.split()[1:]] for line in lines if line.startswith("f ")])
    assert np.array_equal(face_t, split_f)  # every corner keeps its own UV


def test_normals_agree_across_a_uv_seam():
    from pipeline.export.gltf import vertex_normals

    vertices, faces, _, uvs, _, _ = _textured_tube()
    split_v, split_f, _ = _split_along_seam(vertices, faces, uvs)
    normals = vertex_normals(split_v, split_f)
    assert np.allclose(normals[len(vertices):], normals[:len(vertices)][np.unique(faces[np.ptp(uvs[faces, 0], axis=1) > 0.5][uvs[faces[np.ptp(uvs[faces, 0], axis=1) > 0.5], 0] < 0.25])])
    assert np.allclose(normals[: len(vertices)], vertex_normals(vertices, faces), atol=1e-6)
