"""The numba hash encoding against its pure-torch twin: forward values and table gradients, several layouts."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pipeline.errors import InvalidInput
from pipeline.texture.hashgrid import grid_layout, hash_encode, hash_encode_reference, init_table


@pytest.mark.parametrize("n_points,log2_table", [(1, 8), (257, 10), (3000, 14)])
def test_numba_encoding_matches_the_torch_twin(n_points, log2_table):
    layout = grid_layout(levels=6, features=2, log2_table=log2_table, base_res=4, max_res=300)
    assert layout.dense.any() and not layout.dense.all()  # both indexings exercised
    gen = torch.Generator().manual_seed(n_points)
    table = torch.randn(layout.levels, layout.table_size, layout.features, generator=gen)
    points = torch.rand(n_points, 3, generator=gen)
    points[0] = torch.tensor([0.0, 1.0, 0.5])  # grid faces: the clamp keeps the top corner in the last cell
    weights = torch.randn(n_points, layout.out_dim, generator=gen)

    table_fast = table.clone().requires_grad_(True)
    (hash_encode(points, table_fast, layout) * weights).sum().backward()
    table_ref = table.clone().requires_grad_(True)
    out_ref = hash_encode_reference(points, table_ref, layout)
    (out_ref * weights).sum().backward()

    torch.testing.assert_close(hash_encode(points, table, layout), out_ref.detach(), atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(table_fast.grad, table_ref.grad, atol=1e-4, rtol=1e-4)
    assert table_ref.grad.abs().sum() > 0


def test_gradient_matches_finite_differences():
    layout = grid_layout(levels=3, features=2, log2_table=6, base_res=2, max_res=9)
    table = torch.randn(layout.levels, layout.table_size, layout.features, dtype=torch.float64)
    points = torch.rand(5, 3, generator=torch.Generator().manual_seed(1))
    weights = torch.randn(5, layout.out_dim)
    param = table.float().requires_grad_(True)
    (hash_encode(points, param, layout) * weights).sum().backward()
    touched = param.grad.abs().flatten().argsort(descending=True)[:6]
    for flat in touched.tolist():
        step = torch.zeros_like(table).flatten()
        step[flat] = 1e-3
        step = step.view_as(table)
        plus = (hash_encode_reference(points, table + step, layout) * weights).sum()
        minus = (hash_encode_reference(points, table - step, layout) * weights).sum()
        fd = float(plus - minus) / 2e-3
        assert abs(fd - float(param.grad.flatten()[flat])) < 1e-3 * max(1.0, abs(fd))


def test_encoding_interpolates_a_linear_field_exactly():
    """A dense level whose table holds x at each corner returns x at any point (trilinear is exact on linear)."""
    layout = grid_layout(levels=1, features=1, log2_table=12, base_res=8, max_res=8)
    side = 9
    idx = torch.arange(side**3)
    x_corner = (idx % side).float() / 8
    table = torch.zeros(1, layout.table_size, 1)
    table[0, : side**3, 0] = x_corner
    points = torch.rand(100, 3, generator=torch.Generator().manual_seed(2))
    torch.testing.assert_close(hash_encode(points, table, layout)[:, 0], points[:, 0], atol=1e-6, rtol=0)


def test_layout_follows_the_reference_resolutions():
    layout = grid_layout(levels=16, features=2, log2_table=19, base_res=16, max_res=1024)
    assert layout.resolutions[0] == 16 and layout.resolutions[-1] == 1024
    assert layout.out_dim == 32 and layout.dense[:3].all() and not layout.dense[-1]
    assert init_table(layout).abs().max() <= 1e-4


def test_bad_points_name_the_field():
    layout = grid_layout(levels=2, features=2, log2_table=6, base_res=2, max_res=4)
    with pytest.raises(InvalidInput) as err:
        hash_encode(torch.rand(4, 2), init_table(layout), layout)
    assert err.value.field == "points"
    with pytest.raises(InvalidInput) as err:
        grid_layout(levels=0, features=2, log2_table=6, base_res=2, max_res=4)
    assert err.value.field == "levels"


def test_field_round_trips_through_its_file(tmp_path):
    from pipeline.presets import TextureConfig
    from pipeline.texture.field import TextureField, load_field, save_field

    config = TextureConfig(levels=4, log2_table=10, max_res=64)
    field = TextureField(config, np.array([-0.5, -0.5, -0.5]), 1.0, seed=3)
    with torch.no_grad():
        field.table.normal_(0.0, 0.5, generator=torch.Generator().manual_seed(4))
    save_field(field, tmp_path / "netf.pt")
    loaded = load_field(tmp_path / "netf.pt", config)
    points = np.random.default_rng(0).uniform(-0.5, 0.5, (500, 3))
    np.testing.assert_allclose(loaded.colours(points), field.colours(points), atol=2e-3)  # float16 table
    assert np.ptp(field.colours(points)) > 0.01  # not a constant field
