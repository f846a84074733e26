"""Fixtures of the deformer's tests."""

from __future__ import annotations

import numpy as np
import pytest

from .meshes import grid, tube


@pytest.fixture
def tube_mesh() -> tuple[np.ndarray, np.ndarray]:
    return tube()


@pytest.fixture
def grid_mesh() -> tuple[np.ndarray, np.ndarray]:
    return grid()
