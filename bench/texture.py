"""``python -m bench.texture``: the texture stage's parts, each against a baseline measured in the same run:

- hash-grid encoding forward + backward (16 levels x 2 features, 65k points): the numba kernels vs the
  pure-torch twin (eager), at the draft table (2^16) and the reference table (2^19);
- one NeTF fit step (encoding + MLP + Adam) at the draft batch;
- the bake (UV raster at texel centres + field + 16 px dilation) at 512² / 1024² / 2048², against a plain
  ``rasterize`` of the same UV triangles (the floor under it);
- the whole stage in draft (wall and process CPU seconds) on a 640-vertex tube with 24 views of a known colour
  field (PSNR on held-out views);
- ``--garments``: the stage on real upstream outputs, a plain and a striped garment (``generate --until deform``,
  made once into ``--cache`` or read from folders given with ``--garment``), in draft and, with ``--standard``,
  in standard: stage wall and CPU seconds, held-out PSNR of the baked texture and of the field, split into
  interior pixels and the band along silhouettes and occlusion edges, seams, normal map; with ``--steps`` the
  held-out PSNR at fit-step checkpoints of one fit (Adam at a fixed rate: step k is the k-step fit);
- ``--diagnose DIR``: where the striped garment's PSNR goes, on a draft upstream folder made with the embedded
  guide (whose own renders are the truth the Gaussians were grown on): the Gaussians against the truth, and the
  field fitted on the exact template or the fine mesh to the truth or to the Gaussian renders, each scored on
  held-out and training views, over all covered pixels, the interior, the silhouette band and occlusion edges.

Medians of ``--repeats`` runs. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from bench import teacher_chain
from bench.timing import median_seconds


def bench_encoding(repeats: int) -> dict[str, float]:
    from pipeline.texture.hashgrid import grid_layout, hash_encode, hash_encode_reference, init_table

    points = torch.rand(65536, 3, generator=torch.Generator().manual_seed(0))
    weights = torch.randn(65536, 32)
    out = {}
    for log2 in (16, 19):
        layout = grid_layout(16, 2, log2, 16, 1024)
        table = init_table(layout).requires_grad_(True)

        def step(encode):
            table.grad = None
            (encode(points, table, layout) * weights).sum().backward()

        out[f"encode_numba_2^{log2}_s"] = median_seconds(lambda: step(hash_encode), repeats, warmup=1)
        out[f"encode_torch_2^{log2}_s"] = median_seconds(lambda: step(hash_encode_reference), max(1, repeats // 2),
                                                       warmup=1)
    return out


def bench_fit_step(repeats: int) -> dict[str, float]:
    from pipeline.presets import get_preset
    from pipeline.texture.field import TextureField
    from pipeline.texture.fit import PixelSamples, fit_field

    config = dataclasses.replace(get_preset("draft").texture, iterations=10)
    gen = torch.Generator().manual_seed(1)
    normals = torch.nn.functional.normalize(torch.randn(200000, 3, generator=gen), dim=-1)
    samples = PixelSamples(torch.rand(200000, 3, generator=gen), torch.rand(200000, 3, generator=gen),
                           torch.zeros(200000, dtype=torch.int64), normals, torch.ones(200000))
    field = TextureField(config, np.zeros(3), 1.0)
    return {"fit_step_draft_s": median_seconds(lambda: fit_field(field, samples, config), repeats, warmup=1)
            / config.iterations}


def bench_bake(repeats: int) -> dict[str, float]:
    from bench.export import open_tube
    from pipeline.presets import get_preset
    from pipeline.render.mesh_raster import rasterize
    from pipeline.texture.bake import bake_texture, uv_clip
    from pipeline.texture.field import TextureField
    from pipeline.texture.uv import unwrap

    vertices, faces = open_tube(10000)
    field = TextureField.around(vertices, get_preset("draft").texture)
    out = {}
    for size in (512, 1024, 2048):
        started = time.perf_counter()
        mesh = unwrap(vertices, faces, size, 4)
        out[f"unwrap_{size}_s"] = time.perf_counter() - started
        out[f"bake_{size}_s"] = median_seconds(lambda: bake_texture(field.colours, mesh, size, 16), repeats, warmup=1)
        out[f"uv_raster_only_{size}_s"] = median_seconds(
            lambda: rasterize(uv_clip(mesh.uvs), torch.as_tensor(mesh.faces), size, size), repeats, warmup=1)
    return out


def bench_stage() -> dict[str, float]:
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "texture"))
    from texture_scenes import write_stage_inputs

    from pipeline.stage import JobParams, StageContext
    from pipeline.texture.stage import run_texture

    with tempfile.TemporaryDirectory() as folder:
        write_stage_inputs(Path(folder), size_px=256)
        ctx = StageContext(workdir=Path(folder), params=JobParams(prompt="a skirt"), stage_name="texture")
        started, cpu_started = time.perf_counter(), time.process_time()
        metrics = run_texture(ctx).metrics
        return {"stage_draft_s": time.perf_counter() - started, "stage_draft_cpu_s": time.process_time() - cpu_started,
                "stage_psnr_db": metrics["held_out_psnr_db"],
                "stage_seam_ratio": metrics["seam_ratio"], "fit_step_in_stage_s": metrics["fit_seconds_per_step"]}


GARMENTS = {"plain": "a red denim skirt with pleats", "striped": "a navy and white striped t-shirt"}
UPSTREAM_FILES = ("spec.json", "template.ply", "template.openings.json", "gaussians.ply", "views.npz", "coarse.ply",
                  "coarse.openings.json", "fine.ply", "fine.openings.json")


def upstream(name: str, preset: str, cache: Path) -> Path:
    """The folder with ``GARMENTS[name]``'s upstream outputs in ``preset``, made once (``--until deform``)."""
    from pipeline.runner import run_pipeline
    from pipeline.stage import JobParams

    folder = cache / f"{preset}-{name}"
    if not (folder / "fine.ply").is_file():
        print(f"# making the upstream outputs of {GARMENTS[name]!r} ({preset}) in {folder}", flush=True)
        run_pipeline(JobParams(prompt=GARMENTS[name], preset=preset), folder, until="deform")
    return folder


def bench_garment(folder: Path, prompt: str, preset: str, steps: tuple[int, ...] = (),
                  iterations: int | None = None) -> dict[str, float]:
    """The texture stage on a copy of ``folder``'s upstream outputs: seconds and scores (``steps``: the field's
    held-out PSNR at those fit steps, from one more fit; ``iterations``: fit steps in place of the preset's)."""
    import shutil
    from unittest import mock

    from pipeline import presets
    from pipeline.stage import JobParams, StageContext
    from pipeline.texture.stage import run_texture

    chosen = presets.PRESETS[preset]
    if iterations is not None:
        chosen = dataclasses.replace(chosen, texture=dataclasses.replace(chosen.texture, iterations=iterations))

    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as work:
        for name in UPSTREAM_FILES:
            if (folder / name).is_file():
                shutil.copy(folder / name, Path(work) / name)
        ctx = StageContext(workdir=Path(work), params=JobParams(prompt=prompt, preset=preset), stage_name="texture")
        started, cpu_started = time.perf_counter(), time.process_time()
        with mock.patch.dict(presets.PRESETS, {preset: chosen}):
            m = run_texture(ctx).metrics
        out["stage_s"], out["stage_cpu_s"] = time.perf_counter() - started, time.process_time() - cpu_started
        for key in ("held_out_psnr_db", "held_out_psnr_field_db", "held_out_psnr_interior_db",
                    "held_out_psnr_edge_db", "held_out_edge_share", "fit_seconds_per_step", "seam_ratio",
                    "normal_seen_share", "normal_tilt_deg_median"):
            out[key] = float(m.get(key, float("nan")))
        if steps:
            out.update({f"field_psnr_at_{k}_steps_db": v for k, v in _psnr_at_steps(Path(work), preset, steps).items()})
    return out


def _psnr_at_steps(workdir: Path, preset: str, steps: tuple[int, ...]) -> dict[int, float]:
    from pipeline.export.mesh_source import load_garment
    from pipeline.presets import get_preset
    from pipeline.render.mesh_raster import rasterize
    from pipeline.texture.field import TextureField
    from pipeline.texture.fit import fit_field, render_field, surface_samples
    from pipeline.texture.stage import psnr_db, untextured_sources
    from pipeline.texture.views import training_and_held_out

    config = dataclasses.replace(get_preset(preset).texture, iterations=max(steps))
    garment = load_garment(workdir, untextured_sources())
    verts, faces = torch.as_tensor(garment.vertices, dtype=torch.float32), torch.as_tensor(garment.faces)
    train, held = training_and_held_out(workdir, config.train_views, config.held_out_views, 0)
    samples = surface_samples(verts, faces, train.cameras, train.rgb, train.mask)
    both = (rasterize(verts, faces, cameras=held.cameras).coverage > 0) & (held.mask > 0)
    field = TextureField.around(garment.vertices, config, 0)
    scores: dict[int, float] = {}

    def on_step(step: int) -> None:
        if step + 1 in steps:
            with torch.no_grad():
                scores[step + 1] = psnr_db(render_field(field, verts, faces, held.cameras), held.rgb, both)

    fit_field(field, samples, config, 0, on_step=on_step)
    return scores


def _psnr_regions(image: torch.Tensor, reference: torch.Tensor, verts: torch.Tensor, faces: torch.Tensor, cameras,
                  mask: torch.Tensor) -> dict[str, float]:
    """PSNR over pixels the mesh and ``mask`` both cover, and split: interior, silhouette band, occlusion edges."""
    from scipy import ndimage

    from pipeline.render.mesh_raster import rasterize
    from pipeline.texture.stage import DEPTH_JUMP_M, EDGE_PX, psnr_db

    raster = rasterize(verts, faces, cameras=cameras)
    covered, depth = raster.coverage.numpy() > 0, raster.depth.numpy()
    both = covered & (mask.numpy() > 0.5)
    occlusion = np.zeros_like(covered)
    for axis in (1, 2):
        for shift in (1, -1):
            pair = covered & np.roll(covered, shift, axis)
            occlusion |= pair & (np.abs(depth - np.roll(depth, shift, axis)) > DEPTH_JUMP_M)
    occlusion = ndimage.binary_dilation(occlusion, structure=np.ones((1, 3, 3), bool))
    inner = np.stack([ndimage.binary_erosion(b, iterations=EDGE_PX) for b in both])
    regions = {"all": both, "interior": inner & ~occlusion, "silhouette": both & ~inner, "occlusion": inner & occlusion}
    return {k: psnr_db(image, reference, torch.from_numpy(v)) for k, v in regions.items()}


def diagnose(folder: Path, steps: int) -> dict[str, float]:
    """The fidelity diagnosis of ``folder`` (a draft upstream made with the embedded guide)."""
    import trimesh

    from pipeline.guidance.embedded.guide import EmbeddedGuidance
    from pipeline.presets import get_preset
    from pipeline.splats.stage import load_scene
    from pipeline.texture.field import TextureField
    from pipeline.texture.fit import fit_field, render_field, surface_samples
    from pipeline.texture.views import training_and_held_out

    config = dataclasses.replace(get_preset("draft").texture, iterations=steps)
    train, held = training_and_held_out(folder, config.train_views, config.held_out_views, 0)
    guide = EmbeddedGuidance(load_scene(folder, 0))
    truth_train, truth_held = guide.reference_views(train.cameras), guide.reference_views(held.cameras)
    opaque_train, opaque_held = (truth_train.alpha > 0.99).float(), (truth_held.alpha > 0.99).float()
    scene = load_scene(folder, 0)
    template = (torch.as_tensor(scene.vertices_m, dtype=torch.float32), torch.as_tensor(scene.faces))
    fine_mesh = trimesh.load(folder / "fine.ply", process=False, force="mesh")
    fine = (torch.as_tensor(np.asarray(fine_mesh.vertices), dtype=torch.float32),
            torch.as_tensor(np.asarray(fine_mesh.faces)))
    out: dict[str, float] = {}

    def record(label: str, scores: dict[str, float]) -> None:
        out.update({f"{label}_{k}_db": v for k, v in scores.items()})
        print(f"# {label:40s} " + "  ".join(f"{k} {v:6.2f}" for k, v in scores.items()), flush=True)

    record("gaussians_vs_truth_held", _psnr_regions(held.rgb, truth_held.rgb, *template, held.cameras,
                                                    held.mask * opaque_held))
    record("gaussians_vs_truth_train", _psnr_regions(train.rgb, truth_train.rgb, *template, train.cameras,
                                                     train.mask * opaque_train))
    every_fifth = list(range(0, len(train), 5))
    cases = {
        "template_from_truth": (template, truth_train.rgb, opaque_train, truth_held.rgb, opaque_held),
        "template_from_gaussians": (template, train.rgb, train.mask, held.rgb, held.mask),
        "fine_from_gaussians": (fine, train.rgb, train.mask, held.rgb, held.mask),
        "fine_from_truth": (fine, truth_train.rgb, opaque_train, truth_held.rgb, opaque_held),
    }
    for label, (mesh, rgb, mask, held_rgb, held_mask) in cases.items():
        samples = surface_samples(mesh[0], mesh[1], train.cameras, rgb, mask)
        field = TextureField.around(mesh[0].numpy(), config, 0)
        fit_field(field, samples, config, 0)
        with torch.no_grad():
            on_held = render_field(field, *mesh, held.cameras)
            on_train = render_field(field, *mesh, train.cameras[every_fifth])
        record(f"{label}_held", _psnr_regions(on_held, held_rgb, *mesh, held.cameras, held_mask))
        record(f"{label}_train", _psnr_regions(on_train, rgb[every_fifth], *mesh, train.cameras[every_fifth],
                                               mask[every_fifth]))
        if label.endswith("_from_gaussians"):  # the same field against the truth the Gaussians were grown on
            record(f"{label}_held_vs_truth", _psnr_regions(on_held, truth_held.rgb, *mesh, held.cameras,
                                                           held.mask * opaque_held))
    return out


def bench_garments(args: argparse.Namespace) -> dict[str, float]:
    """Draft: both garments; standard (``--standard``): the striped one, the case the end-to-end aim is timed on."""
    given = {("draft", name): Path(d) for name, d in zip(GARMENTS, args.garment or ())}
    if args.standard_garment:
        given["standard", "striped"] = Path(args.standard_garment)
    runs = ([] if args.skip_draft else [("draft", name) for name in GARMENTS]) + (
        [("standard", "striped")] if args.standard else [])
    out: dict[str, float] = {}
    for preset, name in runs:
        folder = given.get((preset, name)) or upstream(name, preset, args.cache)
        figures = bench_garment(folder, GARMENTS[name], preset, tuple(args.steps) if name == "striped" else ())
        out.update({f"{preset}_{name}_{k}": v for k, v in figures.items()})
        if preset == "standard" and args.baseline_steps:
            # Same run, same inputs: the stage with the reference step count, the baseline the preset is cut from.
            figures = bench_garment(folder, GARMENTS[name], preset, iterations=args.baseline_steps)
            out.update({f"{preset}_{name}_{args.baseline_steps}_steps_{k}": v for k, v in figures.items()})
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--garments", action="store_true", help="also run the stage on real upstream outputs")
    parser.add_argument("--garment", nargs=2, metavar=("PLAIN_DIR", "STRIPED_DIR"),
                        help="draft upstream folders to use instead of making them")
    parser.add_argument("--standard", action="store_true", help="with --garments: the striped one in standard too")
    parser.add_argument("--standard-garment", metavar="STRIPED_DIR", help="standard upstream folder to use")
    parser.add_argument("--baseline-steps", type=int, default=600,
                        help="with --standard: also the stage at this many fit steps (0: not)")
    parser.add_argument("--skip-draft", action="store_true", help="with --garments --standard: standard only")
    parser.add_argument("--steps", type=int, nargs="*", default=[], help="with --garments: fit-step checkpoints")
    parser.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "garmentdreamer-bench-texture")
    parser.add_argument("--only-garments", action="store_true", help="skip the kernel and tube parts")
    parser.add_argument("--diagnose", type=Path, metavar="STRIPED_DIR",
                        help="only the fidelity diagnosis of a draft upstream folder (embedded guidance)")
    parser.add_argument("--diagnose-steps", type=int, default=200)
    teacher_chain.add_arguments(parser)
    parser.add_argument("--preset", default="draft", help="with --teacher: the preset the chain runs")
    args = parser.parse_args()
    if args.teacher:
        teacher_chain.main_teacher(args)
        return
    torch.manual_seed(0)
    figures: dict[str, float] = {}
    if args.diagnose:
        print(json.dumps({k: round(v, 3) for k, v in diagnose(args.diagnose, args.diagnose_steps).items()}))
        return
    parts = [] if args.only_garments else [
        lambda: bench_encoding(args.repeats), lambda: bench_fit_step(args.repeats), lambda: bench_bake(args.repeats),
        bench_stage]
    if args.garments or args.only_garments:
        parts.append(lambda: bench_garments(args))
    for part in parts:
        figures.update(part())
    width = max(len(k) for k in figures)
    for key, value in figures.items():
        print(f"{key:<{width}}  {value:10.4f}")
    for log2 in (16, 19) if not args.only_garments else ():
        figures[f"encode_speedup_2^{log2}"] = figures[f"encode_torch_2^{log2}_s"] / figures[f"encode_numba_2^{log2}_s"]
        print(f"{'encode_speedup_2^' + str(log2):<{width}}  {figures[f'encode_speedup_2^{log2}']:10.2f}x")
    print(json.dumps({k: round(v, 4) for k, v in figures.items()}))


if __name__ == "__main__":
    main()
