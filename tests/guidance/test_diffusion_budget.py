"""The diffusion path's budget follows the device its model runs on (the paper's on CUDA, a reduced one on the CPU),
in the splats and texture stages, and the README's table says the same numbers as the presets."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import torch

pytest.importorskip("diffusers")

from garment_fixtures import make_spec, skirt_tube  # noqa: E402

from pipeline.errors import InvalidInput  # noqa: E402
from pipeline.guidance.registry import diffusion_device, preset_for_guidance  # noqa: E402
from pipeline.presets import PRESETS  # noqa: E402
from pipeline.stage import JobParams, StageContext  # noqa: E402

README = Path(__file__).resolve().parents[2] / "README.md"
# The paper's budget (GaussianDreamer / ProlificDreamer figures), written out here, not read from the presets.
PAPER_SDS_STEPS, PAPER_VIEWS, PAPER_VSD_STEPS, PAPER_VSD_PX = 1200, 4, 200, 512
PAPER_RENDER_PX = {"draft": 512, "standard": 768, "high": 1024}


@pytest.fixture
def cuda(monkeypatch):
    """Set whether torch sees a CUDA device."""
    def set_available(available: bool) -> None:
        monkeypatch.setattr(torch.cuda, "is_available", lambda: available)
    return set_available


@pytest.mark.parametrize("name", list(PRESETS))
def test_a_cuda_worker_runs_the_papers_budget(cuda, name):
    cuda(True)
    preset = PRESETS[name]
    assert diffusion_device({"guidance": "diffusion"}) == "cuda"
    run = preset_for_guidance({"guidance": "diffusion"}, preset)
    assert (run.splats.iterations, run.splats.views_per_step) == (PAPER_SDS_STEPS, PAPER_VIEWS)
    assert run.splats.resolution_schedule_px == (PAPER_RENDER_PX[name],)
    assert run.sds.model_size_px is None  # the model's own size
    assert (run.texture.vsd_iterations, run.texture.vsd_render_px) == (PAPER_VSD_STEPS, PAPER_VSD_PX)
    # Only the budget changes: the rest of the preset is the preset's.
    assert run.splats.init_points == preset.splats.init_points and run.deform == preset.deform
    assert run.texture.iterations == preset.texture.iterations


@pytest.mark.parametrize("name", list(PRESETS))
def test_without_cuda_the_reduced_cpu_budget_is_run(cuda, name):
    cuda(False)
    preset = PRESETS[name]
    assert diffusion_device({"guidance": "diffusion"}) == "cpu"
    run = preset_for_guidance({"guidance": "diffusion"}, preset)
    cpu = preset.diffusion_cpu
    assert (run.splats.iterations, run.splats.views_per_step) == (cpu.sds_iterations, cpu.sds_views_per_step)
    assert run.splats.resolution_schedule_px == (cpu.sds_render_px,)
    assert run.sds.model_size_px == cpu.sds_model_size_px
    assert (run.texture.vsd_iterations, run.texture.vsd_render_px) == (cpu.vsd_iterations, cpu.vsd_render_px)
    # A reduction: fewer model pixels scored over the stage than the paper's budget.
    model_px = cpu.sds_model_size_px or 512
    assert cpu.sds_iterations * cpu.sds_views_per_step * model_px ** 2 < PAPER_SDS_STEPS * PAPER_VIEWS * 512 ** 2 / 10


def test_the_device_option_overrides_auto_and_is_checked(cuda):
    cuda(True)
    on_cpu = preset_for_guidance({"guidance": "diffusion", "guidance.device": "cpu"}, PRESETS["draft"])
    assert on_cpu.splats.iterations == PRESETS["draft"].diffusion_cpu.sds_iterations
    cuda(False)
    with pytest.raises(InvalidInput, match="no CUDA device") as err:
        diffusion_device({"guidance": "diffusion", "guidance.device": "cuda"})
    assert err.value.field == "guidance.device"
    with pytest.raises(InvalidInput, match="expected auto, cpu or cuda") as err:
        diffusion_device({"guidance": "diffusion", "guidance.device": "tpu"})
    assert err.value.field == "guidance.device"


def test_the_embedded_guide_keeps_its_own_schedule(cuda):
    cuda(True)
    for options in ({}, {"guidance": "embedded"}):
        assert diffusion_device(options) is None
        assert preset_for_guidance(options, PRESETS["standard"]) is PRESETS["standard"]


def _readme_budget_rows() -> dict[tuple[str, str], list[str]]:
    """(preset, worker) -> the README budget table's cells."""
    text = README.read_text(encoding="utf-8")
    section = text.split("### Diffusion budgets", 1)[1].split("\n#", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip().strip("`") for c in line.strip().strip("|").split("|")]
        if len(cells) >= 8 and cells[0] in PRESETS:
            rows[(cells[0], cells[1])] = cells[2:8]
    return rows


def test_the_readme_table_gives_each_presets_budget():
    rows = _readme_budget_rows()
    for name, preset in PRESETS.items():
        for worker, budget in (("GPU", preset.diffusion_gpu), ("CPU", preset.diffusion_cpu)):
            model = "native" if budget.sds_model_size_px is None else str(budget.sds_model_size_px)
            expected = [str(budget.sds_iterations), str(budget.sds_views_per_step), str(budget.sds_render_px), model,
                        str(budget.vsd_iterations), str(budget.vsd_render_px)]
            assert rows.get((name, worker)) == expected, (name, worker)


def _template_folder(folder: Path) -> Path:
    from pipeline.template.io import write_template_ply

    verts, faces, openings = skirt_tube()
    (folder / "spec.json").write_text(make_spec().to_json())
    write_template_ply(folder / "template.ply", verts, faces)
    doc = {"category": "skirt", "openings": [{"label": k, "loop": [int(i) for i in v]} for k, v in openings.items()]}
    (folder / "template.openings.json").write_text(json.dumps(doc))
    return folder


class _Stop(Exception):
    pass


@pytest.mark.parametrize("gpu", [False, True], ids=["cpu-worker", "gpu-worker"])
def test_the_splats_stage_runs_the_budget_of_its_device(cuda, monkeypatch, tmp_path, tiny_sd_dir, gpu):
    """The stage's optimiser receives the budget of the device the model is loaded on (a GPU worker is played by
    reporting CUDA and recording the device the model is asked for; the tiny model itself stays on the CPU)."""
    import pipeline.guidance.diffusion.sds as sds
    import pipeline.splats.stage as stage
    from pipeline.guidance.diffusion.loading import load_stable_diffusion

    cuda(gpu)
    asked, seen = [], {}
    monkeypatch.setattr(sds, "load_stable_diffusion",
                        lambda model_dir, device: asked.append(device) or load_stable_diffusion(model_dir))

    def fake_optimise(gaussians, guidance, config, framing, seed, progress):
        seen.update(config=config, guidance=guidance)
        raise _Stop

    monkeypatch.setattr(stage, "optimise", fake_optimise)
    params = JobParams(prompt="a red skirt", preset="draft",
                       options={"guidance": "diffusion", "guidance.model_dir": str(tiny_sd_dir)})
    with pytest.raises(_Stop):
        stage.run_splats(StageContext(workdir=_template_folder(tmp_path), params=params, stage_name="splats"))
    budget = PRESETS["draft"].diffusion_gpu if gpu else PRESETS["draft"].diffusion_cpu
    assert asked == ["cuda" if gpu else "cpu"]
    config = seen["config"]
    assert (config.iterations, config.views_per_step, config.resolution_schedule_px) == (
        budget.sds_iterations, budget.sds_views_per_step, (budget.sds_render_px,))
    expected_model_px = budget.sds_model_size_px or 32  # the tiny model's own size
    assert seen["guidance"].size_px == expected_model_px


def test_the_texture_stage_runs_vsd_for_the_budgets_steps(cuda, monkeypatch, tmp_path, tiny_sd_dir):
    import pipeline.texture.stage as texture_stage

    cuda(False)
    seen = {}

    def fake_refine(field, verts, faces, samples, guidance, framing, iterations, render_px, *rest, **kwargs):
        seen.update(iterations=iterations, render_px=render_px, guidance=type(guidance).__name__)
        return []

    monkeypatch.setattr(texture_stage, "refine_with_vsd", fake_refine)
    params = JobParams(prompt="a red skirt", preset="standard",
                       options={"guidance": "diffusion", "guidance.model_dir": str(tiny_sd_dir)})
    texture_stage.refine_stage(StageContext(workdir=tmp_path, params=params, stage_name="texture"),
                               None, None, None, None, None)
    cpu = PRESETS["standard"].diffusion_cpu
    assert seen == {"iterations": cpu.vsd_iterations, "render_px": cpu.vsd_render_px,
                    "guidance": "VariationalScoreDistillation"}
