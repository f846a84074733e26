"""Waistbands are interfaced: their triangles are stiffer in stretch than the fabric, in the engine itself, and so
a full maxi skirt stays on the waist instead of stretching its band over the hips and sliding to the floor."""

from dataclasses import replace

import numpy as np
import pytest

from pipeline.cloth.fabrics import FABRICS
from pipeline.cloth.piece import piece_from_surface
from pipeline.cloth.simulate import ClothSim
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.cut import cut_pattern
from pipeline.pattern.design import KIND_EXAMPLES, design_from_spec
from pipeline.pattern.sewing import INTERFACED_STRETCH_SCALE, interfacing_scale
from pipeline.presets import get_preset
from pipeline.template.sewn import sew_template
from tests.cloth.panels import rectangle


def test_a_faces_stretch_scale_reaches_the_solvers_stiffness():
    uv, faces = rectangle(0.2, 0.2, 5, 5)
    sheet = np.stack([uv[:, 0], np.full(len(uv), 1.0), uv[:, 1]], 1)
    piece = piece_from_surface(sheet, faces)
    scale = np.where(np.arange(len(faces)) % 2 == 0, INTERFACED_STRETCH_SCALE, 1.0)
    fabric = FABRICS["cotton"]
    sim = ClothSim(replace(piece, stretch_scale=scale), fabric, None, None)
    stiffness = sim.model.style3d.tri_aniso_ke.numpy()
    plain = np.array([fabric.stretch_weft_n_m, fabric.stretch_warp_n_m, fabric.shear_n_m])
    np.testing.assert_allclose(stiffness, scale[:, None] * plain[None, :], rtol=1e-6)


def test_only_the_waistbands_are_interfaced(body):
    spec = parse_prompt(KIND_EXAMPLES["tiered skirt"])
    pattern = cut_pattern(design_from_spec(spec, 1), spec, body, 1)
    scale = dict(zip((p.name for p in pattern.panels), interfacing_scale(pattern)))
    assert scale["band_front"] == scale["band_back"] == INTERFACED_STRETCH_SCALE
    assert all(v == 1.0 for name, v in scale.items() if not name.startswith("band_")), scale


def test_an_off_shoulder_casing_is_stiffened_alone(body):
    """The off-shoulder neckline's casing (an elastic in a turned band) takes its own stretch multiple; the
    bodice and sleeves keep the fabric's."""
    from pipeline.pattern.library.offshoulder import CASING_STRETCH_SCALE

    spec = parse_prompt("a white off-shoulder blouse")
    pattern = cut_pattern(design_from_spec(spec, 0), spec, body, 0)
    scale = dict(zip((p.name for p in pattern.panels), interfacing_scale(pattern)))
    assert scale.pop("casing") == CASING_STRETCH_SCALE > INTERFACED_STRETCH_SCALE
    assert set(scale) == {"front", "back", "sleeve_l", "sleeve_r"} and set(scale.values()) == {1.0}, scale


@pytest.mark.slow
def test_a_tiered_maxi_stays_on_the_waist(body):
    # seed 1: the fullest tiers (gather 1.46) and the lowest hem; with the fabric's own stretch in the band the
    # skirt's top edge settled at 0.71 m on a 1.02 m waist and the sew failed crossing the feet
    spec = parse_prompt(KIND_EXAMPLES["tiered skirt"])
    t = sew_template(spec, 1, get_preset("draft").template, body)
    band = np.isin(t.sewn.garment.panel_id, [t.pattern.panel_index("band_front"), t.pattern.panel_index("band_back")])
    waist_y = body.measurements.heights_m["waist"]
    assert t.sewn.garment.vertices_m[band, 1].max() > waist_y - 0.06
    assert t.vertices[:, 1].min() > 0.03  # the hem hangs above the floor
