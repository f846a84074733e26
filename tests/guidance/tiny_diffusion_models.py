"""Tiny randomly initialised diffusion pipelines, built from configs and saved to disk for the loaders to read.

Nothing is downloaded: the CLIP tokenizer gets a byte-level BPE vocabulary written here (every byte as a token,
with and without the end-of-word mark, plus a handful of merges), which is enough for the real tokenizer class to
encode any prompt.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

TEXT_DIM = 32
LATENT_CHANNELS = 4


def _byte_chars() -> list[str]:
    """The 256 printable stand-ins CLIP's byte-level BPE uses for raw bytes (same table as GPT-2's)."""
    printable = list(range(ord("!"), ord("~") + 1)) + list(range(ord("¡"), ord("¬") + 1))
    printable += list(range(ord("®"), ord("ÿ") + 1))
    codes = printable[:]
    extra = 0
    for b in range(256):
        if b not in printable:
            printable.append(b)
            codes.append(256 + extra)
            extra += 1
    return [chr(c) for c in codes]


def write_clip_tokenizer(folder: Path) -> int:
    """Write vocab.json + merges.txt for a CLIPTokenizer into ``folder``; returns the vocabulary size."""
    from transformers import CLIPTokenizer

    chars = _byte_chars()
    merges = [("r", "e"), ("e", "d</w>"), ("s", "h"), ("i", "r"), ("t</w>", "")]
    merges = [m for m in merges if m[1]]
    vocab_tokens = chars + [c + "</w>" for c in chars] + ["".join(m) for m in merges]
    vocab_tokens += ["<|startoftext|>", "<|endoftext|>"]
    vocab = {tok: i for i, tok in enumerate(dict.fromkeys(vocab_tokens))}
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "vocab.json").write_text(json.dumps(vocab))
    (folder / "merges.txt").write_text("#version: 0.2\n" + "\n".join(f"{a} {b}" for a, b in merges) + "\n")
    tokenizer = CLIPTokenizer(str(folder / "vocab.json"), str(folder / "merges.txt"), model_max_length=16)
    tokenizer.save_pretrained(str(folder))
    return len(vocab)


def _tiny_text_encoder(vocab_size: int):
    from transformers import CLIPTextConfig, CLIPTextModel

    config = CLIPTextConfig(
        vocab_size=vocab_size,
        hidden_size=TEXT_DIM,
        intermediate_size=64,
        num_hidden_layers=2,
        num_attention_heads=2,
        max_position_embeddings=16,
        bos_token_id=vocab_size - 2,
        eos_token_id=vocab_size - 1,
        pad_token_id=vocab_size - 1,
    )
    return CLIPTextModel(config)


def _tiny_vae():
    from diffusers import AutoencoderKL

    return AutoencoderKL(
        in_channels=3,
        out_channels=3,
        down_block_types=("DownEncoderBlock2D", "DownEncoderBlock2D"),
        up_block_types=("UpDecoderBlock2D", "UpDecoderBlock2D"),
        block_out_channels=(16, 32),
        latent_channels=LATENT_CHANNELS,
        norm_num_groups=8,
        sample_size=32,
    )


def _tiny_unet(in_channels: int):
    from diffusers import UNet2DConditionModel

    return UNet2DConditionModel(
        sample_size=16,
        in_channels=in_channels,
        out_channels=LATENT_CHANNELS,
        block_out_channels=(16, 32),
        layers_per_block=1,
        down_block_types=("CrossAttnDownBlock2D", "DownBlock2D"),
        up_block_types=("UpBlock2D", "CrossAttnUpBlock2D"),
        cross_attention_dim=TEXT_DIM,
        attention_head_dim=4,
        norm_num_groups=8,
    )


def build_tiny_stable_diffusion(folder: Path, seed: int = 0) -> Path:
    """A random Stable Diffusion pipeline (32² images, 16² latents) saved to ``folder``."""
    from diffusers import DDPMScheduler, StableDiffusionPipeline

    torch.manual_seed(seed)
    vocab_size = write_clip_tokenizer(folder / "_tok")
    from transformers import CLIPTokenizer

    pipe = StableDiffusionPipeline(
        vae=_tiny_vae(),
        text_encoder=_tiny_text_encoder(vocab_size),
        tokenizer=CLIPTokenizer.from_pretrained(str(folder / "_tok")),
        unet=_tiny_unet(LATENT_CHANNELS),
        scheduler=DDPMScheduler(num_train_timesteps=1000, beta_schedule="scaled_linear", steps_offset=1, clip_sample=False),
        safety_checker=None,
        feature_extractor=None,
        requires_safety_checker=False,
    )
    pipe.save_pretrained(str(folder / "sd"), safe_serialization=True)
    return folder / "sd"


def build_tiny_marigold_normals(folder: Path, seed: int = 0) -> Path:
    """A random Marigold normals pipeline (RGB latent + noisy latent into the UNet) saved to ``folder``."""
    from diffusers import DDIMScheduler, MarigoldNormalsPipeline
    from transformers import CLIPTokenizer

    torch.manual_seed(seed)
    vocab_size = write_clip_tokenizer(folder / "_tok")
    pipe = MarigoldNormalsPipeline(
        unet=_tiny_unet(2 * LATENT_CHANNELS),
        vae=_tiny_vae(),
        scheduler=DDIMScheduler(num_train_timesteps=1000, beta_schedule="scaled_linear", prediction_type="v_prediction"),
        text_encoder=_tiny_text_encoder(vocab_size),
        tokenizer=CLIPTokenizer.from_pretrained(str(folder / "_tok")),
        default_processing_resolution=32,
    )
    pipe.save_pretrained(str(folder / "marigold"), safe_serialization=True)
    return folder / "marigold"
