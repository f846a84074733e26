"""preview.png: the garment's colour where the garment is, the body's where the body is, background elsewhere."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from pipeline.export.preview import BACKGROUND_SRGB, BODY_SRGB, PreviewView, render_preview, write_png
from pipeline.parse.colors import srgb_to_linear

GARMENT_SRGB = (0.8, 0.3, 0.2)


def _stand_in_body():
    """A capsule standing on y = 0.5 .. 1.7 m, inside the test tube (radius 0.2 m at y 0.8 .. 1.4)."""
    capsule = trimesh.creation.capsule(height=1.0, radius=0.12)
    vertices = np.asarray(capsule.vertices)[:, [0, 2, 1]] + [0.0, 1.1, 0.0]  # its axis from Z to Y
    return vertices, np.asarray(capsule.faces)


def _to_linear(rgb_uint8):
    c = rgb_uint8.astype(np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


@pytest.fixture(scope="module")
def preview():
    from export_meshes import open_tube

    vertices, faces, _ = open_tube()
    body_v, body_f = _stand_in_body()
    # No highlight here: the tests below read the albedo back through the shading.
    return render_preview(vertices, faces, GARMENT_SRGB, body_v, body_f, size_px=96, specular=0.0)


def test_size_and_type(preview):
    assert preview.rgb.shape == (96, 96, 3) and preview.rgb.dtype == np.uint8
    assert preview.garment_coverage.shape == (96, 96)


def test_garment_pixels_carry_the_garment_colour(preview):
    inside = preview.garment_coverage == 1.0
    assert inside.sum() > 0.1 * inside.size  # the garment fills a good part of the frame
    ratio = _to_linear(preview.rgb[inside]) / np.asarray(srgb_to_linear(GARMENT_SRGB))
    # Shading scales the albedo: the three channels keep its proportions (8-bit rounding aside).
    assert np.abs(ratio - ratio.mean(axis=1, keepdims=True)).max() < 0.05
    assert ratio.mean() > 0.3  # lit, not black


def test_background_and_body_elsewhere(preview):
    empty = (preview.garment_coverage == 0.0) & (preview.body_coverage == 0.0)
    assert empty.sum() > 0.1 * empty.size
    expected = np.round(np.asarray(BACKGROUND_SRGB) * 255).astype(int)
    assert np.abs(preview.rgb[empty].astype(int) - expected).max() <= 1
    body = preview.body_coverage == 1.0
    assert body.sum() > 0  # the body shows above and below the tube
    ratio = _to_linear(preview.rgb[body]) / np.asarray(srgb_to_linear(BODY_SRGB))
    assert np.abs(ratio - ratio.mean(axis=1, keepdims=True)).max() < 0.05


def test_garment_is_framed_in_the_middle(preview):
    rows, cols = np.nonzero(preview.garment_coverage > 0)
    assert rows.min() > 0 and rows.max() < 95 and cols.min() > 0 and cols.max() < 95
    assert abs(cols.mean() - 47.5) < 8 and abs(rows.mean() - 47.5) < 8


def test_the_three_quarter_view_shows_shading_across_the_garment(preview):
    inside = preview.garment_coverage == 1.0
    luminance = _to_linear(preview.rgb).mean(axis=2)
    assert np.ptp(luminance[inside]) > 0.05  # not a flat silhouette


def test_png_round_trip(preview, tmp_path):
    from PIL import Image

    size = write_png(tmp_path / "p.png", preview.rgb)
    assert size == (tmp_path / "p.png").stat().st_size
    assert np.array_equal(np.asarray(Image.open(tmp_path / "p.png").convert("RGB")), preview.rgb)


def test_supersampling_stops_for_large_previews():
    view = PreviewView()
    assert view.factor(512) == 2 and view.factor(1024) == 1


def test_black_cloth_still_shows_its_shape_through_the_highlight():
    from export_meshes import open_tube

    vertices, faces, _ = open_tube()
    shiny = render_preview(vertices, faces, (0.0, 0.0, 0.0), size_px=96, roughness=0.85)
    flat = render_preview(vertices, faces, (0.0, 0.0, 0.0), size_px=96, specular=0.0)
    inside = shiny.garment_coverage == 1.0
    assert flat.rgb[inside].max() == 0  # without it, a black garment is a silhouette
    luminance = shiny.rgb[inside].astype(int).sum(axis=1)
    assert luminance.max() > 60 and np.ptp(luminance) > 40
    # The highlight is grey (a dielectric's reflection keeps the light's colour), never tinted.
    assert np.abs(shiny.rgb[inside].astype(int) - shiny.rgb[inside].mean(axis=1, keepdims=True)).max() <= 1
