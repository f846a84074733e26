import numpy as np
import pytest

from pipeline.deform.metrics import loop_perimeter, surface_distance
from pipeline.deform.smooth import taubin_smooth
from pipeline.geometry import boundary_loops

from .meshes import tube


def _noisy_tube():
    verts, faces = tube(n_around=32, n_rows=16, radius=0.25, height=0.6)
    rng = np.random.default_rng(0)
    return verts, faces, verts + rng.normal(0.0, 0.004, verts.shape)  # noise ~ a tenth of an edge


def test_taubin_raises_normal_consistency_of_a_noisy_surface_without_shrinking_it():
    clean, faces, noisy = _noisy_tube()
    smooth = taubin_smooth(noisy, faces, 10)
    before = surface_distance(noisy, faces, clean, faces, count=6000)
    after = surface_distance(smooth, faces, clean, faces, count=6000)
    # Most of the normal-consistency deficit the noise made is gone.
    assert 1.0 - after["normal_consistency"] < 0.3 * (1.0 - before["normal_consistency"])
    # Closer to the true surface (distance off the cylinder), and not shrunk (Taubin's inflating step).
    radius = {name: np.linalg.norm(v[:, [0, 2]], axis=1) for name, v in (("noisy", noisy), ("smooth", smooth))}
    assert np.abs(radius["smooth"] - 0.25).mean() < 0.5 * np.abs(radius["noisy"] - 0.25).mean()
    assert radius["smooth"].mean() == pytest.approx(0.25, rel=0.01)


def test_taubin_keeps_the_openings_loops_and_perimeters():
    clean, faces, noisy = _noisy_tube()
    smooth = taubin_smooth(noisy, faces, 10)
    loops = boundary_loops(faces)
    assert len(boundary_loops(faces)) == 2 and smooth.shape == noisy.shape
    for loop in loops:
        # The rim is smoothed as a curve: the noise's extra length goes, the opening's size stays.
        assert loop_perimeter(noisy, loop) > 1.005 * loop_perimeter(clean, loop)
        extra = {name: loop_perimeter(v, loop) - loop_perimeter(clean, loop) for name, v in
                 (("noisy", noisy), ("smooth", smooth))}
        assert -0.005 * loop_perimeter(clean, loop) < extra["smooth"] < 0.5 * extra["noisy"]
        rim_height = clean[loop, 1].mean()
        assert float(np.abs(smooth[loop, 1] - rim_height).max()) < 0.006


def test_zero_iterations_is_the_identity_and_bad_factors_are_refused():
    clean, faces, _ = _noisy_tube()
    np.testing.assert_array_equal(taubin_smooth(clean, faces, 0), clean)
    with pytest.raises(ValueError):
        taubin_smooth(clean, faces, 3, lam=0.5, mu=-0.4)
