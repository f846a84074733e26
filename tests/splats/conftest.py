"""Fixtures for the Gaussian stage: a cone skirt written as template files, and the stage run once on it."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "guidance"))

from garment_fixtures import make_spec, skirt_tube  # noqa: E402


def write_template_folder(folder: Path, **spec_kwargs) -> Path:
    """spec.json, template.ply and template.openings.json for the cone skirt, as the template stage writes them."""
    from pipeline.template.io import write_template_ply

    verts, faces, openings = skirt_tube()
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(make_spec(**spec_kwargs).to_json())
    write_template_ply(folder / "template.ply", verts, faces)
    doc = {"category": "skirt", "openings": [{"label": k, "loop": [int(i) for i in v]} for k, v in openings.items()]}
    (folder / "template.openings.json").write_text(json.dumps(doc))
    return folder


@pytest.fixture(scope="session")
def splats_run(tmp_path_factory):
    """The draft splats stage run once through the runner on a red-and-maroon striped cotton skirt."""
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    folder = write_template_folder(tmp_path_factory.mktemp("splats"), pattern="stripes", material="cotton",
                                   details=("waistband",),
                                   colors=[("red", (0.8, 0.1, 0.12)), ("maroon", (0.5, 0.0, 0.05))])
    events: list[dict] = []
    result = run_one_stage(get_stage("splats"), folder, JobParams(prompt="a red striped skirt", seed=3),
                           on_event=events.append)
    return folder, result, events
