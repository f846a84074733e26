"""Prompt wrapping and text embeddings for classifier-free guidance."""

from __future__ import annotations

from typing import Any

import torch


def wrap_prompt(prompt: str, prefix: str, suffix: str) -> str:
    """The user's garment prompt inside the reference wrapper ("A DSLR photo of ..." + an edge-asking suffix)."""
    text = prompt.strip().rstrip(".")
    if prefix and text.lower().startswith(("a ", "an ")):
        text = text[0].lower() + text[1:]
    return f"{prefix}{text}{suffix}"


@torch.no_grad()
def encode_texts(pipe: Any, texts: list[str]) -> torch.Tensor:
    """``[len(texts), L, D]`` text-encoder hidden states for the UNet's cross-attention."""
    tokens = pipe.tokenizer(
        texts,
        padding="max_length",
        max_length=pipe.tokenizer.model_max_length,
        truncation=True,
        return_tensors="pt",
    )
    device = pipe.text_encoder.device
    return pipe.text_encoder(tokens.input_ids.to(device))[0]


def conditional_and_unconditional(pipe: Any, prompt: str, negative_prompt: str) -> tuple[torch.Tensor, torch.Tensor]:
    """Embeddings ``([1, L, D], [1, L, D])`` for the wrapped prompt and the unconditional branch."""
    both = encode_texts(pipe, [prompt, negative_prompt])
    return both[:1], both[1:]
