"""``python -m bench.texture``: the texture stage's parts, each against a baseline measured in the same run:

- hash-grid encoding forward + backward (16 levels x 2 features, 65k points): the numba kernels vs the
  pure-torch twin (eager), at the draft table (2^16) and the reference table (2^19);
- one NeTF fit step (encoding + MLP + Adam) at the draft batch;
- the bake (UV raster at texel centres + field + 16 px dilation) at 512² / 1024² / 2048², against a plain
  ``rasterize`` of the same UV triangles (the floor under it);
- the whole stage in draft (wall and process CPU seconds) on a 640-vertex tube with 24 views of a known colour
  field (PSNR on held-out views).

Medians of ``--repeats`` runs. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch


def _median_s(fn, repeats: int) -> float:
    fn()  # warm-up (numba cache load, allocator)
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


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

        out[f"encode_numba_2^{log2}_s"] = _median_s(lambda: step(hash_encode), repeats)
        out[f"encode_torch_2^{log2}_s"] = _median_s(lambda: step(hash_encode_reference), max(1, repeats // 2))
    return out


def bench_fit_step(repeats: int) -> dict[str, float]:
    from pipeline.presets import get_preset
    from pipeline.texture.field import TextureField
    from pipeline.texture.fit import PixelSamples, fit_field

    config = dataclasses.replace(get_preset("draft").texture, iterations=10)
    gen = torch.Generator().manual_seed(1)
    samples = PixelSamples(torch.rand(200000, 3, generator=gen), torch.rand(200000, 3, generator=gen),
                           torch.zeros(200000, dtype=torch.int64))
    field = TextureField(config, np.zeros(3), 1.0)
    return {"fit_step_draft_s": _median_s(lambda: fit_field(field, samples, config), repeats) / config.iterations}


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
        out[f"bake_{size}_s"] = _median_s(lambda: bake_texture(field.colours, mesh, size, 16), repeats)
        out[f"uv_raster_only_{size}_s"] = _median_s(
            lambda: rasterize(uv_clip(mesh.uvs), torch.as_tensor(mesh.faces), size, size), repeats)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.manual_seed(0)
    figures: dict[str, float] = {}
    for part in (bench_encoding(args.repeats), bench_fit_step(args.repeats), bench_bake(args.repeats),
                 bench_stage()):
        figures.update(part)
    width = max(len(k) for k in figures)
    for key, value in figures.items():
        print(f"{key:<{width}}  {value:10.4f}")
    for log2 in (16, 19):
        figures[f"encode_speedup_2^{log2}"] = figures[f"encode_torch_2^{log2}_s"] / figures[f"encode_numba_2^{log2}_s"]
        print(f"{'encode_speedup_2^' + str(log2):<{width}}  {figures[f'encode_speedup_2^{log2}']:10.2f}x")
    print(json.dumps({k: round(v, 4) for k, v in figures.items()}))


if __name__ == "__main__":
    main()
