"""Template stage (paper §3.1): spec.json + seed -> template.ply + template.openings.json + metrics."""

from __future__ import annotations

import json
import os
from typing import TYPE_CHECKING

from pipeline.errors import InvalidInput
from pipeline.parse.spec import GarmentSpec
from pipeline.stage import StageContext, StageResult
from pipeline.template.io import BODY_NAME, OPENINGS_NAME, PLY_NAME, write_made_for, write_openings, write_template_ply

if TYPE_CHECKING:
    from pipeline.pattern.design import GarmentDesign


def run_template(ctx: StageContext) -> StageResult:
    """Build the garment template and write it with its labelled openings and the body it was made for.

    A sewn garment is cut to the measurements of the job's ``body`` option (an anny shape; the reference body when
    unset); the distance-field template is always made on the reference body (the drape carries it over)."""
    from pipeline.body import load_body
    from pipeline.template.build import build_template
    from pipeline.template.checks import template_metrics

    spec, design = read_spec_and_design(ctx)
    method = template_method(ctx.params.options, spec)
    ctx.progress(0.0, "loading the body")
    reference = load_body()
    body = load_body(made_to_measure_shape(ctx.params.options)) if method == "pattern" else reference
    extra_files: list[str] = []
    extra_metrics: dict = {"method": "field"}
    template = None
    if method == "pattern":
        from pipeline.template.openings import TemplateError
        from pipeline.template.sewn import sew_template, write_sewn_extras

        try:
            template = sew_template(spec, ctx.params.seed, ctx.preset.template, body, progress=ctx.progress,
                                    design=design)
        except TemplateError as exc:
            if ctx.params.options.get("template") == "pattern":
                raise
            # the pattern was the default, not the user's ask: keep the job going on the field template and say why
            extra_metrics = {"method": "field", "pattern_failed": str(exc)}
            body = reference
            ctx.progress(0.5, "the sewn garment failed its checks; making the distance-field template instead")
        else:
            ctx.progress(0.9, "writing files")
            extra_files = write_sewn_extras(ctx.workdir, template)
            extra_metrics = template.metrics
    if template is None:
        start = 0.5 if method == "pattern" else 0.0
        template = build_template(spec, ctx.params.seed, ctx.preset.template, body,
                                  progress=lambda f, m: ctx.progress(start + (0.9 - start) * f, m))
        ctx.progress(0.9, "writing files")
    write_template_ply(ctx.path(PLY_NAME), template.vertices, template.faces)
    write_openings(ctx.path(OPENINGS_NAME), spec.category, template.openings)
    write_made_for(ctx.path(BODY_NAME), body)
    metrics = template_metrics(
        body, template.vertices, template.faces, [o.label for o in template.openings], spec.category
    )
    metrics.update(extra_metrics)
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


TEMPLATE_METHODS = ("pattern", "field")
DEFAULT_ENV = "GARMENTDREAMER_TEMPLATE_DEFAULT"
"""Deployment setting: the method a job gets when its options name none (``pattern`` unless set; ``field`` makes
a fast smoke deployment, and the test suite's jobs that are not about templates use it)."""


def template_method(options, spec: GarmentSpec) -> str:
    """``pattern`` (sewn from a sewing pattern; the default wherever the library has the garment) or ``field``
    (the smooth distance-field template, also what a failed sew falls back to)."""
    from pipeline.pattern.design import has_pattern

    asked = options.get("template")
    if asked is not None and asked not in TEMPLATE_METHODS:
        raise InvalidInput(f"options.template: expected one of {', '.join(TEMPLATE_METHODS)}, got {asked!r}",
                           field="options.template")
    if asked == "pattern" and not has_pattern(spec):
        raise InvalidInput(f"options.template: no sewing pattern for a {spec.category} yet; use 'field'",
                           field="options.template")
    if asked is not None:
        return asked
    default = os.environ.get(DEFAULT_ENV, "pattern")
    if default not in TEMPLATE_METHODS:
        raise InvalidInput(f"{DEFAULT_ENV}: expected one of {', '.join(TEMPLATE_METHODS)}, got {default!r}",
                           field=DEFAULT_ENV)
    return "pattern" if default == "pattern" and has_pattern(spec) else "field"
