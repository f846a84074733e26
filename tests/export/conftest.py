"""Fixtures for the export tests."""

from __future__ import annotations

import pytest

from export_meshes import open_tube


@pytest.fixture
def tube():
    """An open tube: vertices [V, 3], faces [F, 3], rims {"hem", "waist"} -> vertex indices."""
    return open_tube()
