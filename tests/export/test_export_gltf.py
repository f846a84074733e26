"""garment.glb: valid glTF 2.0 (Khronos validator, in the suite), and what we wrote reads back."""

from __future__ import annotations

import io

import numpy as np
import pygltflib
import pytest
import trimesh

from pipeline.export.gltf import build_glb, vertex_normals
from pipeline.export.material import ROUGHNESS_BY_MATERIAL, material_for
from pipeline.export.validate import validate_gltf, validator_available
from pipeline.parse.colors import srgb_to_linear
from pipeline.parse.parser import parse_prompt
from export_meshes import assert_glb_valid, open_tube

needs_validator = pytest.mark.skipif(not validator_available(), reason="node + gltf-validator not installed")


def _glb(vertices, faces, prompt="a crimson silk skirt", extras=None):
    material = material_for(parse_prompt(prompt))
    extras = extras if extras is not None else {"openings": [{"label": "waist", "center": [0.0, 1.0, 0.0]}]}
    data = build_glb(vertices=vertices, faces=faces, material=material, node_extras=extras,
                     generator="GarmentDreamer test")
    return data, material


def test_glb_reads_back_with_its_material_and_extras(tube):
    vertices, faces, _ = tube
    data, material = _glb(vertices, faces)
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    assert gltf.asset.version == "2.0" and gltf.asset.generator == "GarmentDreamer test"
    mat = gltf.materials[0]
    assert mat.doubleSided is True
    crimson_linear = srgb_to_linear((220 / 255, 20 / 255, 60 / 255))
    assert mat.pbrMetallicRoughness.baseColorFactor == pytest.approx([*crimson_linear, 1.0], abs=1e-6)
    assert mat.pbrMetallicRoughness.roughnessFactor == pytest.approx(ROUGHNESS_BY_MATERIAL["silk"])
    assert mat.pbrMetallicRoughness.metallicFactor == 0.0
    assert gltf.nodes[0].extras["openings"][0]["label"] == "waist"
    assert material.roughness < ROUGHNESS_BY_MATERIAL["denim"]  # silk shines, denim does not

    scene = trimesh.load(io.BytesIO(data), file_type="glb", process=False)
    mesh = scene.to_geometry() if hasattr(scene, "to_geometry") else scene.dump(concatenate=True)
    assert len(mesh.vertices) == len(vertices) and len(mesh.faces) == len(faces)
    assert np.allclose(mesh.vertices, vertices, atol=1e-6)
    assert np.array_equal(mesh.faces, faces)


def test_normals_are_unit_and_point_out_of_the_tube(tube):
    vertices, faces, _ = tube
    normals = vertex_normals(vertices, faces)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)
    radial = vertices * [1.0, 0.0, 1.0]
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.min(np.sum(normals * radial, axis=1)) > 0.99


@needs_validator
def test_khronos_validator_reports_no_errors_or_warnings(tube, tmp_path):
    vertices, faces, _ = tube
    data, _ = _glb(vertices, faces)
    (tmp_path / "g.glb").write_bytes(data)
    report = validate_gltf(tmp_path / "g.glb")
    assert report.errors == 0
    assert report.warnings == 0, report.codes(1)
    assert report.infos == 0, report.codes(2)


@needs_validator
def test_large_meshes_switch_to_32_bit_indices_and_still_validate(tmp_path):
    vertices, faces, _ = open_tube(rings=300, segments=240)
    assert len(vertices) > 65535
    data, _ = _glb(vertices, faces)
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    assert gltf.accessors[gltf.meshes[0].primitives[0].indices].componentType == pygltflib.UNSIGNED_INT
    (tmp_path / "big.glb").write_bytes(data)
    assert validate_gltf(tmp_path / "big.glb").errors == 0


@needs_validator
def test_the_validator_does_catch_a_broken_file(tube, tmp_path):
    # Without this, a validator that never complains would pass the tests above.
    vertices, faces, _ = tube
    data, _ = _glb(vertices, faces)
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    gltf.accessors[0].max = [0.0, 0.0, 0.0]  # POSITION bounds that do not hold the data
    gltf.save_binary(str(tmp_path / "bad.glb"))
    report = validate_gltf(tmp_path / "bad.glb")
    assert report.errors > 0
    assert "ACCESSOR_MAX_MISMATCH" in report.codes(0)


def test_pile_cloths_get_a_sheen_in_their_own_colour(tmp_path):
    vertices, faces, _ = open_tube(rings=4, segments=12)
    data, material = _glb(vertices, faces, prompt="a burgundy velvet dress")
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    assert gltf.extensionsUsed == ["KHR_materials_sheen"]
    sheen = gltf.materials[0].extensions["KHR_materials_sheen"]
    assert sheen["sheenColorFactor"] == pytest.approx(list(material.base_color_linear))
    assert sheen["sheenRoughnessFactor"] == pytest.approx(material.sheen_roughness)
    silk, _ = _glb(vertices, faces, prompt="a burgundy silk dress")
    assert not pygltflib.GLTF2.load_from_bytes(silk).extensionsUsed  # smooth weaves have no sheen
    assert_glb_valid(tmp_path, data, "velvet.glb")
