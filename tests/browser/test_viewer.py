"""The three.js viewer in chromium: it draws a real GLB, and every toggle and key changes the pixels as it should."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from tests.browser.garment_glb import write_garment_glb, write_motion_glb

BACKGROUND_RGB = np.array([0xE9, 0xEC, 0xF1])


def _open_in_viewer(page, static_server, name: str):
    page.goto(f"{static_server}/__harness__.html")
    page.viewer_info = page.evaluate(
        """async (name) => {
            const { GarmentViewer } = await import('/js/viewer.js');
            const bytes = await (await fetch('/__files__/' + name)).arrayBuffer();
            window.viewer = new GarmentViewer(document.getElementById('c'));
            return await window.viewer.showGarment(bytes);
        }""",
        name,
    )
    return page


@pytest.fixture
def viewer_page(page, static_server, static_files_dir):
    write_garment_glb(static_files_dir / "skirt.glb")
    yield _open_in_viewer(page, static_server, "skirt.glb")
    assert page.console.errors == []


@pytest.fixture
def normal_mapped_page(page, static_server, static_files_dir):
    write_garment_glb(static_files_dir / "bumpy.glb", normal_map=True)
    yield _open_in_viewer(page, static_server, "bumpy.glb")
    assert page.console.errors == []


def canvas_rgb(page) -> np.ndarray:
    """[H, W, 3] uint8: what the canvas shows, read back as a PNG screenshot."""
    png = page.locator("#c").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int32)


def foreground(rgb: np.ndarray) -> np.ndarray:
    """[H, W] bool: pixels that are not the viewer's background."""
    return np.abs(rgb - BACKGROUND_RGB).sum(axis=-1) > 24


def near(rgb: np.ndarray, colour, tol: int = 60) -> np.ndarray:
    return np.abs(rgb - np.asarray(colour)).sum(axis=-1) < tol


def toggle(page, name: str, on: bool) -> np.ndarray:
    page.evaluate("([name, on]) => window.viewer.setFlag(name, on)", [name, on])
    return canvas_rgb(page)


def test_viewer_reports_the_glb_and_its_labelled_openings(viewer_page):
    info = viewer_page.viewer_info
    assert info["vertices"] == 9 * 33
    assert info["triangles"] == 8 * 32 * 2
    assert sorted(o["label"] for o in info["openings"]) == ["hem", "waist"]
    assert info["hasBody"] is True
    assert info["hasTexture"] is True


def test_viewer_draws_the_textured_garment(viewer_page):
    rgb = canvas_rgb(viewer_page)
    drawn = foreground(rgb)
    assert 0.05 < drawn.mean() < 0.9, f"garment covers {drawn.mean():.1%} of the canvas"
    # Both texture halves are lit and visible from the default camera (lighting darkens, so compare hue).
    blueish = (rgb[..., 2] > rgb[..., 0] + 60) & drawn
    yellowish = (rgb[..., 0] > rgb[..., 2] + 60) & (rgb[..., 1] > rgb[..., 2] + 40) & drawn
    assert blueish.sum() > 200 and yellowish.sum() > 200, (blueish.sum(), yellowish.sum())


def test_texture_toggle_removes_the_colours(viewer_page):
    toggle(viewer_page, "openings", False)
    off = toggle(viewer_page, "texture", False)
    drawn = foreground(off)
    chroma = off.max(axis=-1) - off.min(axis=-1)
    # Untextured, the white base colour shades to greys: hardly any saturated pixel is left.
    assert (chroma[drawn] > 40).mean() < 0.02
    on = toggle(viewer_page, "texture", True)
    assert ((on.max(axis=-1) - on.min(axis=-1))[foreground(on)] > 40).mean() > 0.5


def test_normals_toggle_shows_normal_colours(viewer_page):
    toggle(viewer_page, "openings", False)
    textured = canvas_rgb(viewer_page)
    normals = toggle(viewer_page, "normals", True)
    drawn = foreground(normals)
    assert np.abs(normals - textured).sum(axis=-1)[drawn].mean() > 30
    # MeshNormalMaterial maps view-space normal n to (n + 1) / 2: the side facing the camera (n_z ~ 1) is blue-violet.
    centre = normals[normals.shape[0] // 2, normals.shape[1] // 2]
    assert centre[2] > 200 and centre[2] > centre[1] + 40, centre


def _row_changes(rgb: np.ndarray) -> float:
    """Mean colour change between vertically neighbouring garment pixels: the normal map's bands run up the tube
    (the colour stripes run along it, so they hardly add to this)."""
    drawn = foreground(rgb)
    both = drawn[1:] & drawn[:-1]
    return float(np.abs(rgb[1:] - rgb[:-1]).sum(axis=-1)[both].mean())


def test_normal_map_shades_the_garment_and_goes_off_with_the_texture(normal_mapped_page):
    page = normal_mapped_page
    toggle(page, "openings", False)
    lit_mapped = canvas_rgb(page)
    lit_bare = toggle(page, "texture", False)
    assert _row_changes(lit_mapped) > 3 * _row_changes(lit_bare), (
        _row_changes(lit_mapped), _row_changes(lit_bare))
    # The normals view shows the map's detail while the texture is on, the mesh's own normals when it is off.
    normals_bare = toggle(page, "normals", True)
    normals_mapped = toggle(page, "texture", True)
    assert _row_changes(normals_mapped) > 3 * _row_changes(normals_bare), (
        _row_changes(normals_mapped), _row_changes(normals_bare))


def test_wireframe_toggle_leaves_gaps(viewer_page):
    toggle(viewer_page, "openings", False)
    solid = foreground(canvas_rgb(viewer_page)).sum()
    wire = foreground(toggle(viewer_page, "wireframe", True)).sum()
    assert 0 < wire < 0.8 * solid, (wire, solid)


def test_openings_toggle_draws_coloured_loops(viewer_page):
    colours = [bytes.fromhex(o["colour"].lstrip("#")) for o in viewer_page.viewer_info["openings"]]
    assert len(set(colours)) == 2, "each opening has its own colour"
    on = canvas_rgb(viewer_page)
    off = toggle(viewer_page, "openings", False)
    for colour in colours:
        # Two loops of ~0.35 m radius drawn 3 px wide: hundreds of pixels each.
        assert near(on, tuple(colour)).sum() > 300 + near(off, tuple(colour)).sum(), tuple(colour)


def test_body_toggle_shows_the_body(viewer_page):
    hidden = canvas_rgb(viewer_page)
    shown = toggle(viewer_page, "body", True)
    # The body box reaches above and below the tube, so it adds pixels rather than only replacing them.
    assert foreground(shown).sum() > foreground(hidden).sum() + 500


def yellow_left_share(rgb: np.ndarray) -> float:
    """Share of the yellow stripe's pixels that lie in the canvas's left half."""
    yellow = (rgb[..., 0] > rgb[..., 2] + 60) & (rgb[..., 1] > rgb[..., 2] + 40)
    return yellow[:, : rgb.shape[1] // 2].sum() / max(yellow.sum(), 1)


def test_keyboard_orbits_and_resets(viewer_page):
    toggle(viewer_page, "openings", False)
    viewer_page.locator("#c").focus()  # first, so the focus ring is in every screenshot compared
    before = canvas_rgb(viewer_page)
    for _ in range(12):  # 12 x 7.5 degrees: a quarter turn
        viewer_page.keyboard.press("ArrowLeft")
    turned = canvas_rgb(viewer_page)
    # A quarter turn swaps which side of the screen the yellow stripe is on.
    assert yellow_left_share(before) > 0.7 and yellow_left_share(turned) < 0.3, (
        yellow_left_share(before),
        yellow_left_share(turned),
    )
    viewer_page.keyboard.press("+")
    zoomed = foreground(canvas_rgb(viewer_page)).sum()
    assert zoomed > foreground(turned).sum() * 1.1
    viewer_page.keyboard.press("-")
    assert foreground(canvas_rgb(viewer_page)).sum() < zoomed
    viewer_page.keyboard.press("0")
    reset = canvas_rgb(viewer_page)
    assert np.abs(reset - before).sum(axis=-1).mean() < 2.0


def test_second_garment_replaces_the_first(viewer_page, static_files_dir):
    write_garment_glb(static_files_dir / "skirt-no-body.glb", with_body=False)
    result = viewer_page.evaluate(
        """async () => {
            const before = window.viewer.scene.children.length;
            const bytes = await (await fetch('/__files__/skirt-no-body.glb')).arrayBuffer();
            const info = await window.viewer.showGarment(bytes);
            return { info, before, after: window.viewer.scene.children.length,
                     body: window.viewer.scene.getObjectByName('body') !== undefined };
        }"""
    )
    assert result["info"]["hasBody"] is False
    assert len(result["info"]["openings"]) == 2
    assert result["after"] == result["before"], "the new garment took the old one's place"
    assert result["body"] is False, "the old garment's body left with it"
    assert foreground(toggle(viewer_page, "body", True)).sum() == foreground(toggle(viewer_page, "body", False)).sum()


def test_body_from_a_draped_glb_takes_only_its_body_node(viewer_page, static_files_dir):
    # draped.glb as pipeline/drape writes it: a garment node and a body node; the viewer keeps its own garment.
    write_garment_glb(static_files_dir / "plain.glb", with_body=False)
    write_garment_glb(static_files_dir / "draped.glb", with_body=True)
    result = viewer_page.evaluate(
        """async () => {
            const load = async (name) => (await fetch(`/__files__/${name}`)).arrayBuffer();
            await window.viewer.showGarment(await load('plain.glb'));
            await window.viewer.showBody(await load('draped.glb'));
            let garments = 0;
            window.viewer.scene.traverse((o) => { if (o.name === 'garment') garments += 1; });
            return { garments, body: window.viewer.body?.name };
        }"""
    )
    assert result == {"garments": 1, "body": "body"}
    hidden = foreground(canvas_rgb(viewer_page)).sum()
    assert foreground(toggle(viewer_page, "body", True)).sum() > hidden + 500


def foreground_centre_x(rgb: np.ndarray) -> float:
    """Mean column of the non-background pixels, in pixels."""
    return float(np.nonzero(foreground(rgb))[1].mean())


def test_motion_plays_the_drape_animation_and_scrubs(viewer_page, static_files_dir):
    write_motion_glb(static_files_dir / "animation.glb")
    toggle(viewer_page, "openings", False)
    still = canvas_rgb(viewer_page)
    duration = viewer_page.evaluate(
        """async () => window.viewer.loadMotion(await (await fetch('/__files__/animation.glb')).arrayBuffer())"""
    )
    assert duration == pytest.approx(1.0)
    first = toggle(viewer_page, "motion", True)
    # The clip loops every second and a screenshot can take that long on a loaded machine, so one later frame may
    # land on the same pose: the mixer's clock must run, and one of a few frames must differ from the first.
    clock_s = "() => window.viewer.motion.mixer.time"
    started_s = viewer_page.evaluate(clock_s)
    moved = []
    for _ in range(6):
        viewer_page.wait_for_timeout(150)
        moved.append(float(np.abs(canvas_rgb(viewer_page) - first).sum(axis=-1).mean()))
        if moved[-1] > 1.0:
            break
    assert viewer_page.evaluate(clock_s) > started_s, "the motion's clock does not run"
    assert max(moved) > 1.0, ("the motion does not play", moved)
    # Stopped and scrubbed: the garment is 4 x 5 cm further along +X at the end than at the start.
    viewer_page.evaluate("() => { window.viewer.playMotion(false); window.viewer.setMotionTime(0); }")
    start_x = foreground_centre_x(canvas_rgb(viewer_page))
    viewer_page.evaluate("() => window.viewer.setMotionTime(0.999)")
    end_x = foreground_centre_x(canvas_rgb(viewer_page))
    assert end_x > start_x + 10, (start_x, end_x)
    back = toggle(viewer_page, "motion", False)
    assert np.abs(back - still).sum(axis=-1).mean() < 2.0, "turning motion off shows the still garment again"
