"""The embedded guide follows the spec: named colour, visible pattern, named details, seeded variation."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy import ndimage
from skimage.color import deltaE_ciede2000, rgb2lab

from garment_fixtures import skirt_scene
from pipeline.guidance.base import RenderedViews
from pipeline.guidance.embedded.details import DETAILS
from pipeline.guidance.embedded.guide import EmbeddedGuidance
from pipeline.guidance.embedded.palette import palette_linear
from pipeline.parse.colors import linear_to_srgb
from pipeline.render.cameras import orbit_cameras

SIZE = 192


def _front(size: int = SIZE, azimuth: float = 0.0, elevation: float = 0.0):
    return orbit_cameras(elevation, azimuth, 1.2, 40.0, size, target=(0.0, 0.72, 0.0))


def _ring():
    return orbit_cameras(np.array([0.0, 20.0, -20.0, 30.0]), np.array([0.0, 90.0, 200.0, 300.0]), 1.3, 40.0, 144,
                         target=(0.0, 0.72, 0.0))


def _median_delta_e(rgb: np.ndarray, alpha: np.ndarray, srgb) -> float:
    median = np.median(rgb[alpha >= 0.8], axis=0)
    return float(deltaE_ciede2000(rgb2lab(median[None, None]), rgb2lab(np.asarray(srgb, float)[None, None]))[0, 0])


COLOURS = [
    ("red", (0.80, 0.10, 0.12)), ("navy", (0.0, 0.0, 0.5)), ("forest green", (0.13, 0.55, 0.13)),
    ("white", (0.96, 0.96, 0.94)), ("black", (0.05, 0.05, 0.05)), ("mustard", (0.88, 0.68, 0.2)),
]


LOOKS = [("denim", "solid"), ("leather", "stripes"), ("silk", "floral"), ("knit", "plaid"), ("wool", "checks"),
         ("cotton", "polka dots"), ("corduroy", "camouflage"), ("velvet", "solid"), ("satin", "stripes")]


@pytest.mark.parametrize("name,srgb,material,pattern",
                         [(*COLOURS[i % len(COLOURS)], *LOOKS[i % len(LOOKS)]) for i in range(12)])
def test_named_colour_is_the_median_colour_of_the_lit_garment(name, srgb, material, pattern):
    guide = EmbeddedGuidance(skirt_scene(color=(name, srgb), material=material, pattern=pattern), )
    views = guide.render_targets(_ring())
    delta_e = _median_delta_e(views.rgb.numpy(), views.alpha.numpy(), srgb)
    assert delta_e <= 10.0, f"{name} {material} {pattern}: CIEDE2000 {delta_e:.1f}"


def _second_colour_mask(guide: EmbeddedGuidance, rgb: np.ndarray, alpha: np.ndarray, index: int = 1) -> np.ndarray:
    """Pixels nearer palette colour ``index`` than the main colour (lit garment pixels only)."""
    palette = linear_to_srgb(palette_linear(guide.scene.spec))
    dist = np.linalg.norm(rgb[..., None, :] - palette[None, None], axis=-1)
    return (np.argmin(dist, axis=-1) == index) & (alpha >= 0.99)


def _profile_power(signal: np.ndarray) -> tuple[float, float]:
    """(peak frequency in cycles per sample, peak power / mean power) of a 1D signal's spectrum."""
    signal = signal - signal.mean()
    power = np.abs(np.fft.rfft(signal * np.hanning(len(signal)))) ** 2
    k = int(np.argmax(power[2:])) + 2
    return k / len(signal), float(power[k] / max(power[1:].mean(), 1e-12))


def _front_patch(pattern: str, seed: int = 0):
    guide = EmbeddedGuidance(skirt_scene(seed=seed, pattern=pattern, color=("red", (0.8, 0.1, 0.12))))
    views = guide.render_targets(_front())
    rgb, alpha = views.rgb[0].numpy(), views.alpha[0].numpy()
    rows, cols = np.nonzero(alpha >= 0.99)
    r0, r1 = rows.min() + 6, rows.max() - 6
    c_mid = int(np.median(cols))
    # A central window where the cone faces the camera (little foreshortening) and is fully covered.
    patch = _second_colour_mask(guide, rgb, alpha)[r0:r1, c_mid - 24:c_mid + 24].astype(float)
    return guide, rgb, alpha, patch


def test_stripes_repeat_vertically_only():
    _, _, _, patch = _front_patch("stripes")
    rows, cols = patch.mean(axis=1), patch.mean(axis=0)
    freq_v, peak_v = _profile_power(rows)
    assert peak_v > 8.0 and cols.std() < 0.25 * rows.std()
    assert 1 / 24 < freq_v < 1 / 6  # stripes 4-6 cm apart at about 260 px per metre


def test_plaid_repeats_in_two_directions():
    _, _, _, patch = _front_patch("plaid")
    rows, cols = patch.mean(axis=1), patch.mean(axis=0)
    _, peak_v = _profile_power(rows)
    _, peak_h = _profile_power(cols)
    assert patch.mean() > 0.1
    assert peak_v > 4.0 and peak_h > 4.0
    assert cols.std() > 0.5 * rows.std() and rows.std() > 0.5 * cols.std()


def test_polka_dots_are_round_blobs():
    guide, rgb, alpha, _ = _front_patch("polka dots")
    labels, count = ndimage.label(_second_colour_mask(guide, rgb, alpha))
    sizes = ndimage.sum(np.ones_like(labels), labels, index=np.arange(1, count + 1))
    blobs = [i + 1 for i, s in enumerate(sizes) if s >= 12]
    assert len(blobs) >= 12
    fills = []
    for i in blobs:
        sl = ndimage.find_objects(labels)[i - 1]
        box = (sl[0].stop - sl[0].start) * (sl[1].stop - sl[1].start)
        fills.append(sizes[i - 1] / box)
    assert 0.6 < float(np.median(fills)) < 0.95  # a disc fills pi/4 of its box


def test_floral_has_flowers_with_centres():
    guide, rgb, alpha, _ = _front_patch("floral")
    petals = _second_colour_mask(guide, rgb, alpha, 1)
    centres = _second_colour_mask(guide, rgb, alpha, 2)
    labels, count = ndimage.label(petals | centres)
    with_centre = sum(1 for i in range(1, count + 1) if centres[labels == i].any())
    assert with_centre >= 6


def test_camouflage_uses_three_colours_with_the_main_one_dominant():
    guide, rgb, alpha, _ = _front_patch("camouflage")
    garment = alpha >= 0.99
    shares = [(_second_colour_mask(guide, rgb, alpha, k) & garment).sum() / garment.sum() for k in range(3)]
    assert shares[0] > 0.5 and shares[1] > 0.05 and shares[2] > 0.05


def test_seeds_vary_the_result_and_same_seed_repeats_it():
    a = _front_patch("stripes", seed=1)[1]
    b = _front_patch("stripes", seed=1)[1]
    c = _front_patch("stripes", seed=2)[1]
    assert np.array_equal(a, b)
    assert np.abs(a - c).mean() > 0.02


def _detail_scene(detail: str):
    category = "skirt" if detail in ("pleats", "belt", "waistband", "pockets", "ruffles", "lace trim") else "t-shirt"
    scene = skirt_scene(details=(detail,), category=category, material="polyester")
    if category != "skirt":
        # The same tube read as a top: its upper loop is the neck, the lower the hem; a sleeve end low down.
        openings = {"neck": scene.openings["waist"], "hem": scene.openings["hem"], "arm_l": scene.openings["waist"]}
        scene = type(scene)(spec=scene.spec, vertices_m=scene.vertices_m, faces=scene.faces, openings=openings)
    return scene


@pytest.mark.parametrize("detail", sorted(DETAILS))
def test_each_named_detail_changes_the_views(detail):
    scene = _detail_scene(detail)
    plain = type(scene)(spec=type(scene.spec)(**{**scene.spec.__dict__, "details": ()}), vertices_m=scene.vertices_m,
                        faces=scene.faces, openings=scene.openings)
    azimuth = {"hood": 180.0, "seams": 90.0}.get(detail, 0.0)
    cams = _front(128, azimuth=azimuth, elevation=15.0)
    with_detail = EmbeddedGuidance(scene).render_targets(cams)
    without = EmbeddedGuidance(plain).render_targets(cams)
    covered = with_detail.alpha[0] >= 0.99
    cos = torch.nn.functional.cosine_similarity(with_detail.normals[0], without.normals[0], dim=-1)
    bent = (cos < np.cos(np.radians(3.0))) & covered
    recoloured = ((with_detail.rgb[0] - without.rgb[0]).abs().max(dim=-1).values > 0.05) & covered
    changed = bent | recoloured
    assert int(changed.sum()) >= 30, f"{detail}: {int(changed.sum())} pixels changed"
    assert float(changed.float().sum() / covered.sum()) < 0.9, f"{detail} changed the whole garment"


def test_waistband_sits_at_the_waist():
    scene = _detail_scene("waistband")
    cams = _front(128, elevation=15.0)
    on = EmbeddedGuidance(scene).render_targets(cams)
    plain = type(scene)(spec=type(scene.spec)(**{**scene.spec.__dict__, "details": ()}), vertices_m=scene.vertices_m,
                        faces=scene.faces, openings=scene.openings)
    off = EmbeddedGuidance(plain).render_targets(cams)
    cos = torch.nn.functional.cosine_similarity(on.normals[0], off.normals[0], dim=-1)
    rows = np.nonzero(((cos < 0.999) & (on.alpha[0] >= 0.99)).numpy())[0]
    garment_rows = np.nonzero(on.alpha[0].numpy() >= 0.99)[0]
    top, height = garment_rows.min(), garment_rows.max() - garment_rows.min()
    assert np.percentile(rows, 90) < top + 0.3 * height


def test_loss_is_zero_on_the_targets_and_grows_with_error():
    guide = EmbeddedGuidance(skirt_scene(pattern="checks"))
    cams = _front(64)
    target = guide.render_targets(cams, guide.options.train_supersample)
    exact = guide.loss(RenderedViews(cams, target.rgb, target.alpha, target.normals), 0.5)
    assert float(exact.total) < 1e-6
    rgb = target.rgb.clone().requires_grad_(True)
    worse = guide.loss(RenderedViews(cams, rgb * 0.8, target.alpha, target.normals), 0.5)
    worse.total.backward()
    assert float(worse.total) > 0.01 and float(rgb.grad.abs().sum()) > 0


def test_the_depth_term_charges_depth_off_the_teacher_only_when_weighted():
    from pipeline.guidance.embedded.guide import DEPTH_SCALE_M, EmbeddedOptions

    scene = skirt_scene()
    cams = _front(64)
    plain = EmbeddedGuidance(scene)
    target = plain.render_targets(cams, plain.options.train_supersample)
    depth = (target.depth + 0.005).requires_grad_(True)  # 5 mm behind the teacher everywhere
    off = RenderedViews(cams, target.rgb, target.alpha, target.normals, depth)
    assert "depth" not in plain.loss(off, 0.5).terms  # the default guide fits RGB, coverage and normals only
    weighted = EmbeddedGuidance(scene, EmbeddedOptions(depth_weight=0.05))
    exact = weighted.loss(RenderedViews(cams, target.rgb, target.alpha, target.normals, target.depth), 0.5)
    assert exact.terms["depth"] < 1e-6
    loss = weighted.loss(off, 0.5)
    loss.total.backward()
    assert loss.terms["depth"] == pytest.approx(0.005 / DEPTH_SCALE_M, rel=1e-3)
    assert float(depth.grad.sum()) > 0  # descending moves the depth toward the camera, onto the teacher


def test_surface_colours_match_the_rendered_views():
    """A surface point's colour from the field equals the target pixel that sees it (views agree with the field)."""
    guide = EmbeddedGuidance(skirt_scene(pattern="stripes", material="cotton"))
    cams = _front(128)
    views = EmbeddedGuidance(skirt_scene(pattern="stripes", material="cotton")).render_targets(cams)
    # Points on the front of the cone at mid height, projected into the view.
    theta, y = (a.ravel() for a in np.meshgrid(np.linspace(-0.3, 0.3, 7), np.linspace(0.6, 0.85, 6)))
    r = 0.16 + (0.95 - y) / 0.45 * 0.08
    pts = np.stack([r * np.sin(theta), y, r * np.cos(theta)], axis=1)
    normals = np.stack([np.sin(theta), np.full_like(theta, 0.08 / 0.45), np.cos(theta)], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    expected = guide.surface_rgb(pts, normals)
    uv, _ = cams.project(torch.from_numpy(pts).float())
    cols, rows = uv[0, :, 0].long().numpy(), uv[0, :, 1].long().numpy()
    seen = views.rgb[0].numpy()[rows, cols]
    assert np.median(np.abs(seen - expected).max(axis=1)) < 0.08


def test_prepared_targets_are_the_bits_rendered_one_by_one():
    """``prepare`` renders the training targets on threads; each view must come out as it does alone."""
    cams = _ring()
    threaded = EmbeddedGuidance(skirt_scene(pattern="plaid", details=("pleats",)))
    threaded.prepare(cams)
    alone = EmbeddedGuidance(skirt_scene(pattern="plaid", details=("pleats",)))
    for i in range(len(cams)):
        mine = threaded.render_targets(cams[[i]], threaded.options.train_supersample)
        theirs = alone.render_targets(cams[[i]], alone.options.train_supersample)
        for a, b in ((mine.rgb, theirs.rgb), (mine.alpha, theirs.alpha), (mine.normals, theirs.normals)):
            assert torch.equal(a, b)
        assert float(mine.alpha.sum()) > 100  # the view sees the skirt
    assert len(threaded._cache) == len(cams)  # prepare rendered every view; the reads above added none


def test_a_sewn_garments_print_is_laid_on_its_panels_grain():
    """With a panel chart whose grain runs round the skirt (pattern v = arc across the front), the guide's
    horizontal stripes stand upright: the print follows the cloth it was cut from, not the garment's axis."""
    from dataclasses import replace

    from pipeline.geometry.panel_chart import PanelChart

    scene = skirt_scene(pattern="stripes", color=("red", (0.8, 0.1, 0.12)))
    corners = scene.vertices_m[scene.faces]
    turned = np.stack([corners[..., 1], np.arctan2(corners[..., 0], corners[..., 2]) * 0.3], axis=-1)
    guide = EmbeddedGuidance(replace(scene, print_chart=PanelChart(scene.vertices_m, scene.faces, turned)))
    views = guide.render_targets(_front())
    rgb, alpha = views.rgb[0].numpy(), views.alpha[0].numpy()
    rows, cols = np.nonzero(alpha >= 0.99)
    r0, r1, c_mid = rows.min() + 6, rows.max() - 6, int(np.median(cols))
    patch = _second_colour_mask(guide, rgb, alpha)[r0:r1, c_mid - 24:c_mid + 24].astype(float)
    down, across = patch.mean(axis=1), patch.mean(axis=0)
    assert patch.mean() > 0.1, "the second colour is there"
    assert down.std() < 0.25 * across.std(), (down.std(), across.std())
