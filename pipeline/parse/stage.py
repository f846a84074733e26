"""The ``parse`` stage: ``ctx.params.prompt`` -> ``spec.json``."""

from __future__ import annotations

from pipeline.parse.parser import read_prompt
from pipeline.stage import StageContext, StageResult

SPEC_FILE = "spec.json"


def run_parse(ctx: StageContext) -> StageResult:
    """Read the job's prompt into a GarmentSpec and write it as spec.json."""
    ctx.progress(0.0, "reading the prompt")
    reading = read_prompt(ctx.params.prompt)
    ctx.path(SPEC_FILE).write_text(reading.spec.to_json(), encoding="utf-8")
    ctx.progress(1.0, f"a {reading.spec.category}")
    metrics = {
        "category": reading.spec.category,
        "category_source": reading.category_source,
        "similarity": None if reading.similarity is None else round(reading.similarity, 4),
        "color_given": reading.spec.color_given,
        "notes": len(reading.spec.notes),
    }
    return StageResult(files=(SPEC_FILE,), metrics=metrics)
