"""Fixtures for guidance tests: a tiny random Stable Diffusion pipeline on disk, built once per session."""

from __future__ import annotations

import pytest

from tiny_diffusion_models import build_tiny_stable_diffusion


@pytest.fixture(scope="session")
def tiny_sd_dir(tmp_path_factory):
    pytest.importorskip("diffusers")
    return build_tiny_stable_diffusion(tmp_path_factory.mktemp("tiny_sd"))
