"""Job folders for the teacher tests: a field template of a product kind, and views.npz rendered straight from the
embedded guide's teacher (what perfect Gaussians would hand the deformer; the splats stage is tested apart)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from pipeline.guidance.base import GuidanceScene
from pipeline.guidance.embedded.guide import EmbeddedGuidance
from pipeline.presets import TemplateConfig
from pipeline.render.cameras import paper_views
from pipeline.splats.optimize import Framing
from pipeline.splats.views import write_views_npz

VIEW_PX = 96
FOV_DEG = 40.0


def write_job(folder: Path, prompt: str, seed: int = 0, vertex_budget: int = 1200, view_px: int = VIEW_PX
              ) -> GuidanceScene:
    """spec.json, a field template (template.ply + openings) and teacher views.npz for ``prompt`` in ``folder``."""
    from pipeline.body import load_body
    from pipeline.parse.parser import parse_prompt
    from pipeline.template.build import build_template
    from pipeline.template.io import write_openings, write_template_ply

    spec = parse_prompt(prompt)
    template = build_template(spec, seed, TemplateConfig(vertex_budget=vertex_budget), load_body())
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(spec.to_json())
    write_template_ply(folder / "template.ply", template.vertices, template.faces)
    write_openings(folder / "template.openings.json", spec.category, template.openings)
    openings = {o.label: np.asarray(o.loop, dtype=np.int64) for o in template.openings}
    scene = GuidanceScene(spec=spec, vertices_m=template.vertices, faces=template.faces, openings=openings,
                          seed=seed, workdir=folder)
    guide = EmbeddedGuidance(scene)
    framing = Framing.of(np.asarray(template.vertices), FOV_DEG)
    cameras = paper_views(framing.distance_m, FOV_DEG, view_px, target=framing.center_m)
    views = guide.render_targets(cameras)
    normals = views.normals / views.normals.norm(dim=-1, keepdim=True).clamp_min(1e-6)  # unit, as the stage writes
    write_views_npz(folder / "views.npz", cameras, views.rgb, views.alpha, 0.5, normals * (views.alpha[..., None] > 0),
                    views.depth)
    (folder / "metrics.json").write_text(json.dumps({}))
    return scene
