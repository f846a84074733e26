"""The ordered list of stages. Importable without torch: stage functions load only when a stage runs.

A stage joins the pipeline by adding one ``Stage`` line here, in paper order; final stages run after whichever
stage ``--until`` names.
"""

from __future__ import annotations

from pipeline.errors import InvalidInput
from pipeline.stage import Stage

STAGES: tuple[Stage, ...] = (
    Stage("parse", "pipeline.parse.stage:run_parse"),
    Stage("template", "pipeline.template.stage:run_template", inputs=("spec.json",)),
    Stage("splats", "pipeline.splats.stage:run_splats", inputs=("spec.json", "template.ply"),
          optional_inputs=("template.openings.json", "template.panels.npz", "capture.ply", "capture.spz")),
    # spec.json and the panels: the guidance's truth is rebuilt from them to score the stage (metrics only)
    Stage("deform", "pipeline.deform.stage:run_deform", inputs=("template.ply", "template.openings.json", "views.npz"),
          optional_inputs=("spec.json", "template.panels.npz", "template.body.json")),
    Stage("texture", "pipeline.texture.stage:run_texture", inputs=("views.npz",), optional_inputs=(
        "spec.json", "fine.ply", "fine.openings.json", "coarse.ply", "coarse.openings.json", "template.ply",
        "template.openings.json", "template.panels.npz", "gaussians.ply")),
    # drape: optional (see OPTIONAL_STAGES), the last stage before the final ones
    Stage("drape", "pipeline.drape.stage:run_drape",
          optional_inputs=("spec.json", "template.ply", "template.body.json", "template.panels.npz", "coarse.ply",
                           "fine.ply")),
    Stage(
        "export",
        "pipeline.export.stage:run_export",
        inputs=("spec.json",),
        optional_inputs=(
            "template.ply", "template.openings.json", "template.body.json",
            "coarse.ply", "coarse.openings.json", "fine.ply", "fine.openings.json",
            "textured.ply", "textured.openings.json", "texture.png", "texture_normal.png",
        ),
        final=True,
    ),
)

OPTIONAL_STAGES: dict[str, str] = {"drape": "drape"}
"""Stages that run only when the job's options set this key to true (e.g. ``{"drape": true, "motion": "walk"}``),
or, when the options leave the key out, when the job's preset includes them (``Preset.drape_by_default``)."""


def _option_on(options, key: str, default: bool = False) -> bool:
    value = (options or {}).get(key, default)
    return value.strip().lower() in ("1", "true", "yes", "on") if isinstance(value, str) else bool(value)


def _check_unique(stages: tuple[Stage, ...]) -> None:
    names = [s.name for s in stages]
    dupes = {n for n in names if names.count(n) > 1}
    if dupes:
        raise RuntimeError(f"duplicate stage names: {sorted(dupes)}")


_check_unique(STAGES)

STAGE_NAMES: tuple[str, ...] = tuple(s.name for s in STAGES)
STOPPABLE_STAGES: tuple[str, ...] = tuple(s.name for s in STAGES if not s.final and s.name != "parse")


def get_stage(name: str) -> Stage:
    for stage in STAGES:
        if stage.name == name:
            return stage
    raise KeyError(name)


def plan(until: str | None = None, options=None, preset: str | None = None) -> list[Stage]:
    """Stages to run, in order, for ``--until`` (``None``: every stage). Final stages always close the plan.

    An optional stage (``OPTIONAL_STAGES``) joins when ``options`` (the job's options) switch it on, or when they
    leave it unset and ``preset`` includes it by default.
    """
    from pipeline.presets import get_preset

    by_default = get_preset(preset).drape_by_default if preset is not None else False
    if until is not None and until not in STOPPABLE_STAGES:
        raise InvalidInput(
            f"until: unknown stage {until!r}; expected one of {', '.join(STOPPABLE_STAGES)}", field="until"
        )
    steps: list[Stage] = []
    for stage in STAGES:
        if stage.final:
            continue
        if stage.name not in OPTIONAL_STAGES or _option_on(options, OPTIONAL_STAGES[stage.name], by_default):
            steps.append(stage)
        if stage.name == until:
            break
    return steps + [s for s in STAGES if s.final]
