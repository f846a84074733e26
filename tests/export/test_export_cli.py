"""End to end: ``garmentdreamer generate "a red t-shirt" --until template`` and what the exports hold."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pygltflib
import trimesh
from PIL import Image


def _command() -> list[str]:
    script = Path(sys.executable).parent / "garmentdreamer"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "pipeline"]


def test_generate_a_red_t_shirt_until_template(tmp_path):
    out = tmp_path / "tee"
    done = subprocess.run(
        [*_command(), "generate", "a red t-shirt", "--out", str(out), "--until", "template"],
        capture_output=True, text=True, timeout=600, check=False,
    )
    assert done.returncode == 0, done.stderr
    assert f"garment: {(out / 'garment.glb').resolve()}" in done.stdout
    for name in ("spec.json", "template.ply", "template.openings.json", "garment.glb", "garment.obj",
                 "garment.mtl", "preview.png", "metrics.json"):
        assert (out / name).is_file(), name

    metrics = json.loads((out / "metrics.json").read_text())
    export = metrics["export"]
    template_labels = sorted(o["label"] for o in json.loads((out / "template.openings.json").read_text())["openings"])
    assert template_labels == ["arm_l", "arm_r", "hem", "neck"]
    assert export["opening_labels"] == template_labels
    assert export["boundary_loops"] == 4 and export["source"] == "template.ply"
    if export["gltf_validator"] == "khronos":
        assert export["gltf_errors"] == 0

    template = trimesh.load(out / "template.ply", process=False)
    assert (export["vertices"], export["faces"]) == (len(template.vertices), len(template.faces))
    gltf = pygltflib.GLTF2().load(str(out / "garment.glb"))
    assert sorted(o["label"] for o in gltf.nodes[0].extras["openings"]) == template_labels
    assert gltf.accessors[0].count == len(template.vertices)
    obj = trimesh.load(out / "garment.obj", process=False, force="mesh")
    assert np.allclose(obj.vertices, template.vertices, atol=1e-5)

    image = np.asarray(Image.open(out / "preview.png").convert("RGB")).astype(int)
    red = (image[..., 0] > 120) & (image[..., 1] < 50) & (image[..., 2] < 50)
    assert red.mean() > 0.05
