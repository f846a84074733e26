"""garment.obj + garment.mtl: what CAD tools import, read back by trimesh and by line."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from pipeline.export.material import material_for
from pipeline.export.obj import write_obj
from pipeline.parse.parser import parse_prompt


def test_obj_loads_back_with_the_same_counts_and_positions(tube, tmp_path):
    vertices, faces, _ = tube
    material = material_for(parse_prompt("a mustard yellow corduroy skirt"))
    obj_bytes, mtl_bytes = write_obj(tmp_path / "garment.obj", tmp_path / "garment.mtl", vertices, faces, material)
    assert obj_bytes == (tmp_path / "garment.obj").stat().st_size and mtl_bytes > 0
    mesh = trimesh.load(tmp_path / "garment.obj", process=False, force="mesh")
    assert len(mesh.vertices) == len(vertices) and len(mesh.faces) == len(faces)
    assert np.allclose(mesh.vertices, vertices, atol=1e-6)
    # trimesh read the MTL next to it: Kd is the sRGB colour, as 8-bit.
    mustard = np.array([0xE1, 0xAD, 0x01])
    assert np.abs(mesh.visual.material.main_color[:3].astype(int) - mustard).max() <= 1


def test_obj_lines_pair_every_vertex_with_its_normal(tube, tmp_path):
    vertices, faces, _ = tube
    material = material_for(parse_prompt("a navy skirt"))
    write_obj(tmp_path / "g.obj", tmp_path / "g.mtl", vertices, faces, material)
    lines = (tmp_path / "g.obj").read_text().splitlines()
    kinds = [line.split(" ", 1)[0] for line in lines]
    assert kinds.count("v") == len(vertices) and kinds.count("vn") == len(vertices)
    assert kinds.count("f") == len(faces)
    assert kinds.index("mtllib") < kinds.index("usemtl") < kinds.index("f")
    assert "mtllib g.mtl" in lines and f"usemtl {material.name}" in lines
    first_face = next(line for line in lines if line.startswith("f "))
    a, b, c = faces[0] + 1
    assert first_face == f"f {a}//{a} {b}//{b} {c}//{c}"
    normals = np.array([[float(x) for x in line.split()[1:]] for line in lines if line.startswith("vn ")])
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)


def test_mtl_declares_the_material_in_srgb(tmp_path, tube):
    vertices, faces, _ = tube
    material = material_for(parse_prompt("a crimson dress"))
    write_obj(tmp_path / "g.obj", tmp_path / "g.mtl", vertices, faces, material)
    mtl = dict(line.split(" ", 1) for line in (tmp_path / "g.mtl").read_text().splitlines() if not line.startswith("#"))
    assert mtl["newmtl"] == material.name
    assert [float(x) for x in mtl["Kd"].split()] == pytest.approx([220 / 255, 20 / 255, 60 / 255], abs=1e-6)
    assert float(mtl["Pr"]) == pytest.approx(material.roughness)


def test_material_names_are_safe_for_obj():
    material = material_for(parse_prompt("a pale lilac t-shirt"))
    assert material.name == "cotton_pale_lilac"
    assert material.name.isascii() and " " not in material.name
