"""Diffusion-path step costs on this machine, with a Stable-Diffusion-1.5-sized model: what the CPU budget is set by.

``python -m bench.diffusion_budget`` prints a table, then one JSON line. No weights can be downloaded here, so the
test suite's tiny random pipeline (``tests/guidance/tiny_diffusion_models``: its tokenizer) is scaled up to SD 1.5's
architecture (UNet 320-640-1280-1280 with 768-wide cross-attention over 77 tokens, the 4-level 128-512 VAE, a
12-layer 768-wide CLIP text encoder), randomly initialised: a step costs what it costs with real weights, since the
arithmetic does not depend on the values. Each row times one real step of this project's code (``ScoreDistillation``
/ ``VariationalScoreDistillation.image_loss`` forward + backward to the images, the LoRA step for VSD) at a model
size, median of ``BENCH_DIFFUSION_REPEATS`` (default 1) after one warm-up: wall seconds and process CPU seconds.
Baseline in the same run: the tiny test pipeline itself (32 px), loaded from disk through the product's loader.

The per-preset stage estimates multiply these by the CPU budget's step counts (``pipeline/presets.py``) and add the
Gaussian / texture renders per step measured by ``bench.splats`` / ``bench.texture`` (not repeated here).
``BENCH_DIFFUSION_SIZES`` (default ``256,512``) picks the model sizes. Load average is printed beside each row:
2 cores are shared with other work here, and a loaded machine inflates every figure.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import pipeline.render  # noqa: F401  (sets the OpenMP wait policy before torch loads)

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "guidance"))


def sd15_sized_pipeline(folder: Path):
    """A StableDiffusionPipeline with SD 1.5's shapes and random weights, built in memory."""
    import torch
    from diffusers import AutoencoderKL, DDPMScheduler, StableDiffusionPipeline, UNet2DConditionModel
    from transformers import CLIPTextConfig, CLIPTextModel, CLIPTokenizer

    from tiny_diffusion_models import write_clip_tokenizer

    torch.manual_seed(0)
    vocab_size = write_clip_tokenizer(folder / "tok")
    tokenizer = CLIPTokenizer.from_pretrained(str(folder / "tok"), model_max_length=77)
    text_encoder = CLIPTextModel(CLIPTextConfig(
        vocab_size=vocab_size, hidden_size=768, intermediate_size=3072, num_hidden_layers=12,
        num_attention_heads=12, max_position_embeddings=77, bos_token_id=vocab_size - 2,
        eos_token_id=vocab_size - 1, pad_token_id=vocab_size - 1))
    unet = UNet2DConditionModel(  # diffusers' defaults are SD 1.x's UNet; the latent size of 512 px images
        sample_size=64, cross_attention_dim=768, attention_head_dim=8)
    vae = AutoencoderKL(
        in_channels=3, out_channels=3, latent_channels=4, layers_per_block=2, sample_size=512,
        block_out_channels=(128, 256, 512, 512), down_block_types=("DownEncoderBlock2D",) * 4,
        up_block_types=("UpDecoderBlock2D",) * 4)
    scheduler = DDPMScheduler(num_train_timesteps=1000, beta_schedule="scaled_linear", clip_sample=False,
                              steps_offset=1)
    pipe = StableDiffusionPipeline(vae=vae, text_encoder=text_encoder, tokenizer=tokenizer, unet=unet,
                                   scheduler=scheduler, safety_checker=None, feature_extractor=None,
                                   requires_safety_checker=False)
    for module in (pipe.unet, pipe.vae, pipe.text_encoder):
        module.requires_grad_(False)
        module.eval()
    return pipe


def _params_m(module) -> float:
    return sum(p.numel() for p in module.parameters()) / 1e6


def _timed(fn, repeats: int) -> tuple[float, float]:
    """(median wall seconds, median process CPU seconds, all threads) of ``repeats`` calls after one warm-up. On a
    shared machine the CPU figure is the one load does not inflate; wall = CPU / threads on an idle one."""
    import statistics

    fn()
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def main() -> None:
    import torch

    from pipeline.guidance.diffusion.sds import ScoreDistillation
    from pipeline.guidance.diffusion.vsd import VariationalScoreDistillation
    from pipeline.presets import SDSConfig, VSDConfig

    from pipeline.guidance.diffusion.loading import load_stable_diffusion
    from tiny_diffusion_models import build_tiny_stable_diffusion

    sizes = [int(s) for s in os.environ.get("BENCH_DIFFUSION_SIZES", "256,512").split(",")]
    repeats = int(os.environ.get("BENCH_DIFFUSION_REPEATS", "1"))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        # Baseline, same run: the test suite's tiny pipeline (32 px), loaded from disk through the product's loader.
        tiny = load_stable_diffusion(str(build_tiny_stable_diffusion(Path(tmp) / "tiny")))
        tiny_sds = ScoreDistillation(tiny, "a red denim skirt", SDSConfig(), seed=0)
        tiny_images = torch.rand(1, 3, 32, 32).requires_grad_(True)

        def tiny_step() -> None:
            tiny_images.grad = None
            tiny_sds.image_loss(tiny_images, 0.5).total.backward()

        wall, cpu = _timed(tiny_step, 5)
        rows.append({"step": "sds (tiny test model)", "model_px": 32, "views": 1, "seconds": wall,
                     "cpu_seconds": cpu, "load": os.getloadavg()[0]})
        started = time.perf_counter()
        pipe = sd15_sized_pipeline(Path(tmp))
        build_s = time.perf_counter() - started
        sizes_m = {"unet": _params_m(pipe.unet), "vae": _params_m(pipe.vae), "text": _params_m(pipe.text_encoder)}
        for px in sizes:
            sds = ScoreDistillation(pipe, "a red denim skirt", SDSConfig(model_size_px=px), seed=0)
            images = torch.rand(1, 3, px, px).requires_grad_(True)

            def sds_step() -> None:
                images.grad = None
                sds.image_loss(images, 0.5).total.backward()

            wall, cpu = _timed(sds_step, repeats)
            rows.append({"step": "sds", "model_px": px, "views": 1, "seconds": wall, "cpu_seconds": cpu,
                         "load": os.getloadavg()[0]})
        # VSD: its LoRA is attached in place, so after the SDS rows.
        vsd = VariationalScoreDistillation(pipe, "a red denim skirt", VSDConfig(), seed=0)
        for px in sizes:
            vsd.size_px = px
            images = torch.rand(1, 3, px, px).requires_grad_(True)

            def vsd_step() -> None:
                images.grad = None
                vsd.image_loss(images, 0.5).total.backward()
                vsd.after_backward()

            wall, cpu = _timed(vsd_step, repeats)
            rows.append({"step": "vsd", "model_px": px, "views": 1, "seconds": wall, "cpu_seconds": cpu,
                         "load": os.getloadavg()[0]})

    print(f"SD-1.5-sized random pipeline: UNet {sizes_m['unet']:.0f} M, VAE {sizes_m['vae']:.0f} M, "
          f"text {sizes_m['text']:.0f} M parameters; built in {build_s:.1f} s; torch threads "
          f"{torch.get_num_threads()}")
    print(f"{'step':<22}{'model px':>10}{'views':>7}{'wall s / step':>15}{'CPU s / step':>14}{'load':>7}")
    for row in rows:
        print(f"{row['step']:<22}{row['model_px']:>10}{row['views']:>7}{row['seconds']:>15.2f}"
              f"{row['cpu_seconds']:>14.2f}{row['load']:>7.1f}")
    print(json.dumps({"benchmark": "diffusion_budget", "parameters_m": sizes_m, "rows": rows,
                      "threads": torch.get_num_threads()}))


if __name__ == "__main__":
    main()
