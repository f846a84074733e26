"""The ``parse`` stage: ``ctx.params.prompt`` (and the job's seed and body) -> ``spec.json``, the garment's spec and
its design."""

from __future__ import annotations

from pipeline.parse.parser import read_prompt
from pipeline.stage import StageContext, StageResult

SPEC_FILE = "spec.json"


def run_parse(ctx: StageContext) -> StageResult:
    """Read the job's prompt into a GarmentSpec, fill its design for the job's seed and body, and write both as
    spec.json (the design's notes merged into the spec's)."""
    from pipeline.pattern.design import design_from_spec
    from pipeline.pattern.design_record import CutFor, merged_notes, spec_json_with_design
    from pipeline.template.stage import made_to_measure_shape

    ctx.progress(0.0, "reading the prompt")
    reading = read_prompt(ctx.params.prompt)
    design = design_from_spec(reading.spec, ctx.params.seed)
    cut_for = CutFor.of_job(made_to_measure_shape(ctx.params.options))
    ctx.path(SPEC_FILE).write_text(spec_json_with_design(reading.spec, design, ctx.params.seed, cut_for),
                                   encoding="utf-8")
    ctx.progress(1.0, f"a {reading.spec.category}")
    metrics = {
        "category": reading.spec.category,
        "kind": design.kind,
        "category_source": reading.category_source,
        "similarity": None if reading.similarity is None else round(reading.similarity, 4),
        "color_given": reading.spec.color_given,
        "notes": len(merged_notes(reading.spec, design)),
    }
    return StageResult(files=(SPEC_FILE,), metrics=metrics)
