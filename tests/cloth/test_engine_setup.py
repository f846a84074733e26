"""The engine's set-up: the cold-start notice is given once per cache, and fabrics carry their sources."""

from pipeline.cloth import engine
from pipeline.cloth.fabrics import FABRICS


def test_the_first_simulation_on_a_cache_says_it_compiles_and_later_ones_do_not(tmp_path, monkeypatch):
    monkeypatch.setenv("GARMENTDREAMER_CACHE_DIR", str(tmp_path))
    said: list[str] = []
    engine.announce_cold_start(said.append)
    assert said == [engine.COLD_START_NOTICE]
    engine.mark_warm()
    engine.announce_cold_start(said.append)
    assert said == [engine.COLD_START_NOTICE]
    assert engine.kernel_cache_dir() == tmp_path / "warp"


def test_every_fabric_has_physical_values_and_says_where_they_come_from():
    for fabric in FABRICS.values():
        assert 20 <= fabric.areal_density_g_m2 <= 1000 and fabric.source
        assert fabric.stretch_weft_n_m <= fabric.stretch_warp_n_m and fabric.shear_n_m < fabric.stretch_weft_n_m
        assert 0.1 <= fabric.bending_warp_unm <= 1000 and 0.1 <= fabric.friction <= 0.8
        low, high = fabric.cusick_range_pct
        assert 0 < low < high <= 100


def test_a_piece_whose_triangle_starts_with_no_area_is_refused_by_name():
    """The engine would drop that triangle and then count its bending edges one triangle short ("Expected 7052
    edge parameter values, got 7054": a belt over a dart's wedge, two vertices placed on one point)."""
    import numpy as np
    import pytest

    from pipeline.cloth.piece import ClothPiece
    from pipeline.cloth.simulate import ClothSim

    uv = np.array([[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    xyz = np.array([[0.0, 1.0, 0.0], [0.1, 1.0, 0.0], [0.1, 1.0, 0.0], [0.0, 1.1, 0.0]])  # 1 and 2 on one point
    with pytest.raises(ValueError, match="1 triangles start with no area"):
        ClothSim(ClothPiece(xyz, faces, uv, faces), FABRICS["cotton"], None, None)
