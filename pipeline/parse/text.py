"""Prompt text checks and normalisation: what the lexicon is matched against."""

from __future__ import annotations

import re
import unicodedata

from pipeline.errors import InvalidInput

MAX_PROMPT_CHARS = 500

_WORD = re.compile(r"[^\W_]+")


def check_prompt(prompt: object) -> str:
    """The prompt, NFKC-normalised and stripped; refused (field ``prompt``) when not usable text."""
    if not isinstance(prompt, str):
        raise InvalidInput(f"prompt: expected text, got {type(prompt).__name__}", field="prompt")
    text = unicodedata.normalize("NFKC", prompt).strip()
    if not text:
        raise InvalidInput("prompt: expected a description of a garment, got empty text", field="prompt")
    if len(text) > MAX_PROMPT_CHARS:
        raise InvalidInput(
            f"prompt: expected at most {MAX_PROMPT_CHARS} characters, got {len(text)}", field="prompt"
        )
    return text


def words(text: str) -> list[str]:
    """Lower-case words without accents, split on anything that is not a letter or digit.

    ``"Crème T-Shirt 👕, 3/4 sleeves"`` -> ``["creme", "t", "shirt", "3", "4", "sleeves"]``.
    """
    folded = unicodedata.normalize("NFKC", text).casefold()
    stripped = "".join(ch for ch in unicodedata.normalize("NFKD", folded) if not unicodedata.combining(ch))
    # Possessives and apostrophes inside a word ("women's") must not leave a stray "s" behind.
    stripped = re.sub(r"['\u2019]s\b", "", stripped)
    return _WORD.findall(stripped)
