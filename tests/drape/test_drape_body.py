"""A skirt on the anny body: posing matches load_body, the drape never crosses and follows the legs, the GLBs
validate and read back."""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pygltflib
import pytest

from pipeline.body import load_body
from pipeline.body.pose import bone_labels, make_proxy, pose_body
from pipeline.cli import main
from pipeline.drape.drape import DrapeConfig, DrapeRequest, drape_garment
from pipeline.drape.motion import motion_rotations
from pipeline.drape.stage import drape_metrics, write_outputs
from tests.drape.garments import skirt_around

REPO = Path(__file__).resolve().parents[2]
# the product's body (6000 triangles) and substeps; fewer frames than a job (12 fps, a quarter second of settle)
SMALL = DrapeConfig(fps=12.0, settle_s=0.25)


@pytest.fixture(scope="module")
def body():
    return load_body()


@pytest.fixture(scope="module")
def skirt(body):
    return skirt_around(body.vertices, body.landmarks["waist"][1], body.landmarks["knee_l"][1] + 0.1, 64, 18)


@pytest.fixture(scope="module")
def walked(skirt):
    vertices, faces = skirt
    return drape_garment(vertices, faces, DrapeRequest(motion="walk", seconds=0.5), SMALL)


def test_zero_pose_is_the_loaded_body_and_raising_arms_lifts_the_wrists(body):
    labels = bone_labels()
    rotations = motion_rotations("arms_raised", labels, fps=2.0, seconds=2.0)
    frames = pose_body(rotations)
    assert np.abs(frames.vertices_m[0] - body.vertices).max() < 1e-9
    wrist = np.argmin(np.linalg.norm(body.vertices - body.landmarks["wrist_l"], axis=1))
    assert frames.vertices_m[-1, wrist, 1] > body.vertices[wrist, 1] + 0.2
    feet = body.vertices[:, 1] < 0.05
    assert np.abs(frames.vertices_m[-1, feet] - body.vertices[feet]).max() < 1e-6  # the legs did not move


def test_proxy_vertices_ride_on_the_full_mesh(body):
    proxy = make_proxy(body.vertices, body.faces, 1500)
    rest = proxy.apply(body.vertices)
    assert 600 < len(rest) < 1000 and len(proxy.faces) <= 1500
    distance = body.distance_query().signed_distance(rest)
    assert np.abs(distance).max() < 1e-6


def test_walk_is_penetration_free_every_frame(walked, skirt):
    assert len(walked.frame_metrics) == 7
    for frame in walked.frame_metrics:
        assert frame["garment_body_intersections"] == 0
        assert frame["garment_self_intersections"] == 0
        assert frame["min_distance_m"] > 0.0
        assert frame["max_stretch"] < 1.3
    assert walked.summary["engine"].startswith("newton Style3D")
    assert walked.garment_frames_m.shape == (7, len(skirt[0]), 3)
    assert np.isfinite(walked.garment_frames_m).all()


def test_the_hem_swings_with_the_legs(walked, skirt):
    """In the first half stride the left leg swings forward and the right back: so does the hem over each."""
    vertices, _ = skirt
    hem = np.arange(len(vertices))[-64:]  # the skirt's last ring
    over_left, over_right = hem[vertices[hem, 0] > 0.03], hem[vertices[hem, 0] < -0.03]
    body = walked.body_frames_m
    left_thigh = (body[0, :, 1] < 0.55) & (body[0, :, 1] > 0.4) & (body[0, :, 0] > 0)
    assert body[3, left_thigh, 2].mean() > body[0, left_thigh, 2].mean() + 0.02  # t = 0.25 s: left leg forward
    left_z = walked.garment_frames_m[:, over_left, 2].mean(1)
    right_z = walked.garment_frames_m[:, over_right, 2].mean(1)
    assert left_z.max() > left_z[0] + 0.02 and right_z.min() < right_z[0] - 0.02
    assert 2 <= int(np.argmax(left_z)) <= 6  # it follows the leg's swing, a frame or two behind it


def test_glbs_validate_and_read_back(walked, tmp_path):
    files = write_outputs(walked, tmp_path)
    assert files == ("draped.glb", "animation.glb")
    gltf = pygltflib.GLTF2().load(str(tmp_path / "animation.glb"))
    assert [n.name for n in gltf.nodes] == ["garment", "body"]
    garment = gltf.meshes[0].primitives[0]
    assert len(garment.targets) == len(walked.times_s) - 1 and len(gltf.animations[0].channels) == 2
    blob = gltf.binary_blob()
    last = gltf.accessors[garment.targets[-1]["POSITION"]]
    view = gltf.bufferViews[last.bufferView]
    delta = np.frombuffer(blob[view.byteOffset : view.byteOffset + view.byteLength], dtype=np.float32).reshape(-1, 3)
    expected = walked.garment_frames_m[-1] - walked.garment_frames_m[0]
    assert np.abs(delta - expected).max() < 1e-6
    still = pygltflib.GLTF2().load(str(tmp_path / "draped.glb"))
    assert len(still.nodes) == 2 and not still.animations
    metrics = drape_metrics(walked)
    assert json.loads(json.dumps(metrics))["per_frame"][0]["garment_body_intersections"] == 0
    if shutil.which("node") and (REPO / "node_modules" / "gltf-validator").is_dir():
        for name in files:
            run = subprocess.run(["node", str(REPO / "tools/validate_gltf.mjs"), str(tmp_path / name)],
                                 capture_output=True, text=True, timeout=120)
            report = json.loads(run.stdout)
            assert report["issues"]["numErrors"] == 0, report["issues"]["messages"][:5]


def test_cli_refuses_a_missing_garment_naming_it(tmp_path, capsys):
    assert main(["drape", str(tmp_path / "nothing.glb"), "--motion", "walk", "--out", str(tmp_path / "out")]) == 2
    assert "garment" in capsys.readouterr().err


def test_fit_carries_the_garment_to_another_shape_and_pushes_it_out(body, skirt):
    from pipeline.body.shape import BodyShape
    from pipeline.drape.fit import FitConfig, pbd_fit, transfer_to_body

    heavy = load_body(BodyShape(weight=0.95, height=0.7))
    vertices, faces = skirt
    assert (heavy.distance_query().signed_distance(vertices) < 0).any()  # as made, it cuts into the heavier body
    proxy = make_proxy(body.vertices, body.faces, 3000)
    placed = transfer_to_body(vertices, proxy.apply(body.vertices), proxy.apply(heavy.vertices), proxy.faces)
    fitted, unresolved = pbd_fit(placed, faces, proxy.apply(heavy.vertices), proxy.faces, FitConfig())
    assert unresolved == 0
    assert heavy.distance_query().signed_distance(fitted).min() > -2e-3  # outside, to within the proxy's error
    assert placed[:, 1].max() > vertices[:, 1].max() + 0.05  # carried up with the taller waist


def test_cli_drapes_a_garment_file(skirt, tmp_path, monkeypatch, capsys):
    import trimesh

    from pipeline.drape import stage as drape_stage

    monkeypatch.setattr(drape_stage, "DrapeConfig", lambda: SMALL)
    garment = tmp_path / "skirt.ply"
    trimesh.Trimesh(*skirt, process=False).export(garment)
    out = tmp_path / "out"
    code = main(["drape", str(garment), "--motion", "arms_raised", "--seconds", "0.0833", "--fabric", "silk",
                 "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["drape"]["frames"] == 2 and metrics["seconds"]["drape"] > 0
    assert metrics["drape"]["fabric"] == "silk"
    assert metrics["drape"]["max_garment_body_intersections"] == 0
    assert (out / "draped.glb").is_file() and (out / "animation.glb").is_file()


def _shoulder_line_deg(points_m: np.ndarray) -> float:
    """Direction of the widest horizontal spread (the shoulder line of a shirt or a body), in degrees mod 180."""
    centred = points_m[:, [0, 2]] - points_m[:, [0, 2]].mean(0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    return float(np.degrees(np.arctan2(axis[1], axis[0])) % 180.0)


def test_a_shirt_turns_with_the_body_it_is_on(body):
    """The body turns 90 degrees about its axis: skin friction (the collider's surface velocity) takes the shirt along."""
    from tests.sewn_garments import sewn_garment

    shirt = sewn_garment("a red t-shirt")
    turned = drape_garment(shirt.vertices, shirt.faces, DrapeRequest(motion="turn", seconds=1.0), SMALL)
    start, end = (_shoulder_line_deg(turned.garment_frames_m[i]) for i in (0, -1))
    body_end = _shoulder_line_deg(turned.body_frames_m[-1])
    turned_deg = (end - start) % 180.0
    assert 80.0 < turned_deg < 100.0, (start, end)
    assert min(abs(end - body_end), 180 - abs(end - body_end)) < 6.0  # lined up with the body's shoulders
    assert turned.summary["max_garment_body_intersections"] == 0
