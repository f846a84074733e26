"""Template stage (paper §3.1): spec.json + seed -> template.ply + template.openings.json + metrics."""

from __future__ import annotations

import os

from pipeline.errors import InvalidInput
from pipeline.parse.spec import GarmentSpec
from pipeline.stage import StageContext, StageResult
from pipeline.template.io import OPENINGS_NAME, PLY_NAME, write_openings, write_template_ply


def run_template(ctx: StageContext) -> StageResult:
    """Build the garment template on the reference body and write it with its labelled openings."""
    from pipeline.body import load_body
    from pipeline.template.build import build_template
    from pipeline.template.checks import template_metrics

    spec_path = ctx.path("spec.json")
    try:
        spec = GarmentSpec.from_json(spec_path.read_text(encoding="utf-8"))
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, InvalidInput):
            raise
        raise InvalidInput(f"spec.json: not a garment spec ({exc})", field="spec") from None
    ctx.progress(0.0, "loading the body")
    body = load_body()
    method = template_method(ctx.params.options, spec)
    extra_files: list[str] = []
    extra_metrics: dict = {"method": "field"}
    if method == "pattern":
        from pipeline.template.sewn import sew_template, write_sewn_extras

        template = sew_template(spec, ctx.params.seed, ctx.preset.template, body, progress=ctx.progress)
        ctx.progress(0.9, "writing files")
        extra_files = write_sewn_extras(ctx.workdir, template)
        extra_metrics = template.metrics
    else:
        template = build_template(spec, ctx.params.seed, ctx.preset.template, body, progress=ctx.progress)
        ctx.progress(0.9, "writing files")
    write_template_ply(ctx.path(PLY_NAME), template.vertices, template.faces)
    write_openings(ctx.path(OPENINGS_NAME), spec.category, template.openings)
    metrics = template_metrics(
        body, template.vertices, template.faces, [o.label for o in template.openings], spec.category
    )
    metrics.update(extra_metrics)
    ctx.progress(1.0, "template ready")
    return StageResult(files=(PLY_NAME, OPENINGS_NAME, *extra_files), metrics=metrics)


TEMPLATE_METHODS = ("pattern", "field")
DEFAULT_ENV = "GARMENTDREAMER_TEMPLATE_DEFAULT"
"""Deployment setting: the method a job gets when its options name none (``pattern`` unless set; ``field`` makes
a fast smoke deployment, and the test suite's jobs that are not about templates use it)."""


def template_method(options, spec: GarmentSpec) -> str:
    """``pattern`` (sewn from a sewing pattern; the default wherever the library has the garment) or ``field``
    (the smooth distance-field template; the only one for jumpsuits)."""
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
