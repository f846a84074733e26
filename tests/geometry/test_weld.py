"""Welding seam-split vertices back into one sheet."""

import numpy as np

from pipeline.geometry.weld import weld, weld_index


def test_weld_index_keeps_first_appearance_order_and_maps_copies():
    vertices = np.array([[1.0, 0, 0], [0, 0, 0], [0, 1.0, 0], [1.0, 0, 0], [0, 1.0, 0]])
    first, inverse = weld_index(vertices)
    assert first.tolist() == [0, 1, 2]
    assert inverse.tolist() == [0, 1, 2, 0, 2]
    assert np.array_equal(vertices[first][inverse], vertices)


def test_weld_without_seams_is_the_identity():
    rng = np.random.default_rng(0)
    vertices = rng.normal(size=(50, 3))
    faces = rng.integers(0, 50, size=(30, 3))
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    welded_v, welded_f = weld(vertices, faces)
    assert np.array_equal(welded_v, vertices) and np.array_equal(welded_f, faces)


def test_weld_drops_faces_that_collapse():
    vertices = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [1.0, 0, 0]])
    welded_v, welded_f = weld(vertices, np.array([[0, 1, 2], [0, 1, 3]]))
    assert len(welded_v) == 3 and welded_f.tolist() == [[0, 1, 2]]
