"""The viewer's splat display in chromium: Spark (served like three.js) draws our .spz and .ply where the garment
mesh is, the mesh / splats / both choice and the capture toggle change the pixels as they should, Spark decodes our
.spz to the values we wrote, and nothing is fetched from outside the page's own server."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tests.browser.garment_glb import write_garment_glb
from tests.browser.garment_splats import write_tube_splats
from tests.browser.test_viewer import canvas_rgb, foreground

SPLATS_DRAWN_TIMEOUT_S = 20.0
CAPTURE_OFFSET_M = (0.6, 0.0, 0.0)

OPEN_JS = """async ([glb, splats]) => {
    const { GarmentViewer } = await import('/js/viewer.js');
    window.viewer = new GarmentViewer(document.getElementById('c'));
    const bytes = async (name) => (await fetch('/__files__/' + name)).arrayBuffer();
    const garment = glb ? await window.viewer.showGarment(await bytes(glb)) : null;
    window.viewer.setFlag('openings', false);  // the loops' lines would count as garment pixels
    const counts = {};
    for (const [cloud, file] of splats) {
        counts[cloud] = (await window.viewer.showSplats(cloud, await bytes(file), file)).count;
    }
    return { garment, counts };
}"""


def reddish(rgb: np.ndarray) -> np.ndarray:
    """The splats' red (tests/browser/garment_splats.SPLAT_RGB), lit or not: no mesh colour is red."""
    return (rgb[..., 0] > rgb[..., 1] + 60) & (rgb[..., 0] > rgb[..., 2] + 60)


def greenish(rgb: np.ndarray) -> np.ndarray:
    return (rgb[..., 1] > rgb[..., 0] + 60) & (rgb[..., 1] > rgb[..., 2] + 40)


def mesh_colours(rgb: np.ndarray) -> np.ndarray:
    """The tube texture's blue and yellow."""
    blue = rgb[..., 2] > rgb[..., 0] + 60
    yellow = (rgb[..., 0] > rgb[..., 2] + 60) & (rgb[..., 1] > rgb[..., 2] + 40)
    return blue | yellow


def display(page, mode: str) -> None:
    page.evaluate("(mode) => window.viewer.setDisplay(mode)", mode)


def wait_for_pixels(page, test, minimum: int) -> np.ndarray:
    """The canvas once ``test(rgb)`` holds on at least ``minimum`` pixels: Spark sorts in a worker and draws on the
    frame after, so the first frame after a change may not show the splats yet."""
    deadline = time.monotonic() + SPLATS_DRAWN_TIMEOUT_S
    while True:
        rgb = canvas_rgb(page)
        if test(rgb).sum() >= minimum or time.monotonic() > deadline:
            return rgb
        time.sleep(0.2)


@pytest.fixture
def requests_seen(page):
    seen: list[str] = []
    page.on("request", lambda request: seen.append(request.url))
    return seen


@pytest.mark.parametrize("suffix", [".spz", ".ply"])
def test_splats_draw_where_the_garment_is(page, static_server, static_files_dir, requests_seen, suffix):
    write_garment_glb(static_files_dir / "tube.glb", with_body=False)
    write_tube_splats(static_files_dir / f"tube{suffix}", n=6000)
    page.goto(f"{static_server}/__harness__.html")
    opened = page.evaluate(OPEN_JS, ["tube.glb", [["gaussians", f"tube{suffix}"]]])
    assert opened["counts"] == {"gaussians": 6000}

    mesh = canvas_rgb(page)  # the display starts at the mesh alone
    mesh_mask = foreground(mesh)
    assert 0.1 < mesh_mask.mean() < 0.9 and not reddish(mesh).any()

    display(page, "splats")
    splats = wait_for_pixels(page, reddish, minimum=int(0.5 * mesh_mask.sum()))
    splat_mask = foreground(splats)
    assert (reddish(splats) == splat_mask).mean() > 0.98, "the splats alone show only their own colour"
    assert mesh_colours(splats).sum() < 0.005 * splats.shape[0] * splats.shape[1]
    # The Gaussians lie on the mesh's surface: the two silhouettes agree but for the discs' soft edges.
    iou = (splat_mask & mesh_mask).sum() / (splat_mask | mesh_mask).sum()
    assert iou > 0.85, f"splat / mesh silhouette IoU {iou:.3f}"

    display(page, "both")
    both = wait_for_pixels(page, reddish, minimum=200)
    assert mesh_colours(both).sum() > 200 and reddish(both).sum() > 200
    assert page.console.errors == []

    origin = static_server.rstrip("/")
    outside = [url for url in requests_seen if not (url.startswith(origin + "/") or url.startswith(("data:", "blob:")))]
    assert outside == [], f"fetched from outside the page's server: {outside}"
    assert any(url.endswith("/vendor/spark/spark.module.js") for url in requests_seen)


def test_spark_decodes_our_spz_to_the_values_written(page, static_server, static_files_dir):
    cloud = write_tube_splats(static_files_dir / "decode.spz", n=500, seed=4)
    page.goto(f"{static_server}/__harness__.html")
    page.evaluate(OPEN_JS, [None, [["gaussians", "decode.spz"]]])
    decoded = page.evaluate("() => window.viewer.splats.sample('gaussians', 500)")
    assert len(decoded) == 500
    centres = np.array([s["center"] for s in decoded])
    # Spark keeps centres as float16 (1 mm steps near 1 m) after our 1/4096 m fixed point
    np.testing.assert_allclose(centres, cloud.means.numpy(), atol=1.5e-3)
    np.testing.assert_allclose([s["opacity"] for s in decoded], cloud.opacities.numpy(), atol=2 / 255)
    rgb = np.array([s["color"] for s in decoded])
    np.testing.assert_allclose(rgb, np.tile(np.array([200, 40, 40]) / 255, (500, 1)), atol=3 / 255)
    scales = np.array([s["scales"] for s in decoded])
    np.testing.assert_allclose(np.log(scales), np.log(cloud.scales.numpy()), atol=0.1)
    # Rotations as rotations: the disc's normal (its local z axis) turned by Spark's quaternion matches ours.
    q = np.array([s["quaternion"] for s in decoded])  # x y z w
    ours = cloud.quats.numpy()[:, [1, 2, 3, 0]]
    assert (np.abs((q * ours).sum(axis=1)) > 0.995).all()
    assert page.console.errors == []


def test_capture_toggle_shows_and_hides_the_capture(page, static_server, static_files_dir):
    # No mesh: the view frames the two clouds.
    write_tube_splats(static_files_dir / "gaussians.spz", n=3000)
    write_tube_splats(static_files_dir / "capture.spz", n=3000, rgb=(40, 190, 60), offset_m=CAPTURE_OFFSET_M)
    page.goto(f"{static_server}/__harness__.html")
    opened = page.evaluate(OPEN_JS, [None, [["gaussians", "gaussians.spz"], ["capture", "capture.spz"]]])
    assert opened["counts"] == {"gaussians": 3000, "capture": 3000}
    display(page, "splats")
    shown = wait_for_pixels(page, greenish, minimum=500)
    assert greenish(shown).sum() > 500 and reddish(shown).sum() > 500
    # Beside the garment, to its right (+x) as the camera looks from +z.
    columns = np.nonzero(greenish(shown))[1]
    assert np.median(columns) > np.median(np.nonzero(reddish(shown))[1])
    page.evaluate("() => window.viewer.setFlag('capture', false)")
    hidden = wait_for_pixels(page, lambda rgb: ~greenish(rgb), minimum=shown.shape[0] * shown.shape[1])
    assert greenish(hidden).sum() == 0 and reddish(hidden).sum() > 500
    with pytest.raises(Exception, match="unknown viewer display"):
        page.evaluate("() => window.viewer.setDisplay('points')")
