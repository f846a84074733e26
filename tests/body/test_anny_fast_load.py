"""The vectorised blend-shape reader gives anny's own tensors, bit for bit, on anny's own files."""

from pathlib import Path

import numpy as np
import pytest
import torch

import anny
from anny.models import full_model

from pipeline.body import anny_fast_load

FILES = sorted((Path(anny.__file__).parent / "data" / "mpfb2" / "targets").rglob("*.target.gz"))


class _Decimetres:
    """A world transformation with a visible effect (anny's own scales decimetres and turns the axes)."""

    def apply(self, x):
        return x @ torch.tensor([[0.0, 0.1, 0.0], [0.0, 0.0, 0.1], [0.1, 0.0, 0.0]], dtype=x.dtype)


def _anny_loader():
    return anny_fast_load.ANNY_LOADER or full_model.load_blend_shape


@pytest.mark.parametrize("index", [0, len(FILES) // 3, len(FILES) // 2, len(FILES) - 1])
def test_the_same_tensor_as_annys_reader(index):
    assert len(FILES) > 1000, "anny ships its MakeHuman targets"
    original = _anny_loader()
    assert original is not anny_fast_load.read_blend_shape
    for dtype in (torch.float32, torch.float64):
        theirs = original(FILES[index], 19158, _Decimetres(), dtype)
        ours = anny_fast_load.read_blend_shape(FILES[index], 19158, _Decimetres(), dtype)
        assert ours.dtype == theirs.dtype and torch.equal(ours, theirs)
        assert theirs.abs().sum() > 0


def test_a_repeated_vertex_keeps_its_last_line_and_bad_ids_are_refused(tmp_path):
    import gzip

    path = tmp_path / "t.target.gz"
    with gzip.open(path, "wt") as f:
        f.write("3 0.1 0.2 0.3\n1 1 1 1\n3 0.5 0.6 0.7\n")
    ours = anny_fast_load.read_blend_shape(path, 5, _Decimetres(), torch.float64)
    theirs = _anny_loader()(path, 5, _Decimetres(), torch.float64)
    assert torch.equal(ours, theirs)
    np.testing.assert_allclose(ours[3].numpy(), _Decimetres().apply(torch.tensor([[0.5, 0.6, 0.7]], dtype=torch.float64))[0])
    with gzip.open(path, "wt") as f:
        f.write("7 0.1 0.2 0.3\n")
    with pytest.raises(ValueError, match="vertex ids"):
        anny_fast_load.read_blend_shape(path, 5, _Decimetres(), torch.float64)
