"""Template stage (paper §3.1): spec.json + seed -> template.ply + template.openings.json + metrics."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

from pipeline.errors import InvalidInput
from pipeline.parse.spec import GarmentSpec
from pipeline.stage import StageContext, StageResult
from pipeline.template.io import BODY_NAME, OPENINGS_NAME, PLY_NAME, write_made_for, write_openings, write_template_ply

if TYPE_CHECKING:
    from pipeline.pattern.design import GarmentDesign


def run_template(ctx: StageContext) -> StageResult:
    """Cut the garment's sewing pattern to the measurements of the job's ``body`` option (an anny shape; the
    reference body when unset), sew and settle it on the cloth engine, and write it with its labelled openings, the
    body it was made for and the pattern's own files. A garment that fails its checks fails the stage, naming the
    check (there is no second way to make a template to fall back on)."""
    from pipeline.body import load_body
    from pipeline.template.checks import template_metrics
    from pipeline.template.sewn import sew_template, write_sewn_extras

    refuse_template_option(ctx.params.options)
    spec, design = read_spec_and_design(ctx)
    ctx.progress(0.0, "loading the body")
    body = load_body(made_to_measure_shape(ctx.params.options))
    template = sew_template(spec, ctx.params.seed, ctx.preset.template, body, progress=ctx.progress, design=design)
    ctx.progress(0.9, "writing files")
    extra_files = write_sewn_extras(ctx.workdir, template)
    write_template_ply(ctx.path(PLY_NAME), template.vertices, template.faces)
    write_openings(ctx.path(OPENINGS_NAME), spec.category, template.openings)
    write_made_for(ctx.path(BODY_NAME), body)
    metrics = template_metrics(
        body, template.vertices, template.faces, [o.label for o in template.openings], spec.category
    )
    metrics.update(template.metrics)
    metrics["made_for"] = body.shape.to_dict()
    ctx.progress(1.0, "template ready")
    return StageResult(files=(PLY_NAME, OPENINGS_NAME, BODY_NAME, *extra_files), metrics=metrics)


def read_spec_and_design(ctx: StageContext) -> tuple[GarmentSpec, "GarmentDesign | None"]:
    """spec.json's spec and the design the parse stage filled (checked against the job's seed and body); the
    design is None for a spec.json written before the parse stage filled one (the sewing builds it then)."""
    from pipeline.pattern.design_record import CutFor, read_design

    try:
        data = json.loads(ctx.path("spec.json").read_text(encoding="utf-8"))
        spec = GarmentSpec.from_dict(data)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, InvalidInput):
            raise
        raise InvalidInput(f"spec.json: not a garment spec ({exc})", field="spec") from None
    design = read_design(data, ctx.params.seed, CutFor.of_job(made_to_measure_shape(ctx.params.options)))
    return spec, design


def made_to_measure_shape(options):
    """The anny shape a sewn garment is cut for: the job's ``body`` option (checked where the drape checks it), or
    None for the reference body."""
    from pipeline.drape.options import parse_drape_options

    return parse_drape_options(options).shape


def refuse_template_option(options) -> None:
    """``options.template`` chose between the sewn template and the distance-field one this stage made before every
    garment kind had a pattern; a client still sending it hears what became of it rather than getting a garment it
    did not ask for."""
    asked = options.get("template")
    if asked is not None and asked != "pattern":
        raise InvalidInput(f"options.template: every garment is sewn from its pattern now; the distance-field template "
                           f"({asked!r}) is gone (leave the option out)", field="options.template")
