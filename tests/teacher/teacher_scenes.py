"""Job folders for the teacher tests: the sewn template of a product kind, and views.npz rendered straight
from the embedded guide's teacher (what perfect Gaussians would hand the deformer; the splats stage is tested apart)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pipeline.guidance.base import GuidanceScene
from pipeline.guidance.embedded.guide import EmbeddedGuidance
from pipeline.pattern.design import KIND_EXAMPLES
from pipeline.render.cameras import paper_views
from pipeline.splats.optimize import Framing
from pipeline.splats.views import write_views_npz

TEACHER_PROMPTS = {
    "pleated skirt": KIND_EXAMPLES["pleated skirt"],
    "shirt": "a white shirt with a collar and button placket",
    "cargo trousers": "khaki cargo trousers with pockets",
}
"""The issue's three kinds the gain is asserted on: a pleated skirt, a shirt with a collar and placket, trousers with
pockets."""
VIEW_PX = 96
FOV_DEG = 40.0


def write_job(folder: Path, prompt: str, seed: int = 0, vertex_budget: int = 3000, view_px: int = VIEW_PX,
              teacher_views: bool = True) -> GuidanceScene:
    """spec.json, the sewn template (template.ply + openings + template.panels.npz, sewn as the template stage sews
    it, at the draft preset's budget by default) and teacher views.npz for ``prompt`` in ``folder``
    (``teacher_views`` False: no views.npz, for the splats stage to write)."""
    from pipeline.geometry.panel_chart import load_panel_chart
    from pipeline.parse.parser import parse_prompt
    from pipeline.template.io import write_openings, write_template_ply
    from pipeline.template.sewn import PANELS_NAME, write_sewn_extras
    from tests.sewn_garments import sewn_garment

    spec = parse_prompt(prompt)
    template = sewn_garment(prompt, seed, vertex_budget)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(spec.to_json())
    write_template_ply(folder / "template.ply", template.vertices, template.faces)
    write_openings(folder / "template.openings.json", spec.category, template.openings)
    write_sewn_extras(folder, template)  # the print is laid in the pattern's coordinates, as the splats stage's guide lays it
    openings = {o.label: np.asarray(o.loop, dtype=np.int64) for o in template.openings}
    scene = GuidanceScene(spec=spec, vertices_m=template.vertices, faces=template.faces, openings=openings,
                          seed=seed, workdir=folder,
                          print_chart=load_panel_chart(folder / PANELS_NAME, template.vertices, template.faces))
    (folder / "metrics.json").write_text(json.dumps({}))
    if not teacher_views:
        return scene
    guide = EmbeddedGuidance(scene)
    framing = Framing.of(np.asarray(template.vertices), FOV_DEG)
    cameras = paper_views(framing.distance_m, FOV_DEG, view_px, target=framing.center_m)
    views = guide.render_targets(cameras)
    normals = views.normals / views.normals.norm(dim=-1, keepdim=True).clamp_min(1e-6)  # unit, as the stage writes
    write_views_npz(folder / "views.npz", cameras, views.rgb, views.alpha, 0.5, normals * (views.alpha[..., None] > 0),
                    views.depth)
    (folder / "metrics.json").write_text(json.dumps({}))
    return scene
