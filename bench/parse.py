"""``python -m bench.parse``: prompt parsing, lexicon path and sentence-model fallback, against the baseline of
reading the category with the sentence model alone (one embedding per prompt, nearest category example).

Prompts: the development set (tests/parse/data/dev_prompts.tsv). Reports median time per prompt and how many
categories each way gets right, the model's cold load, and the fallback's time on words the lexicon lacks.
Last line: one JSON object.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEV_SET = REPO / "tests" / "parse" / "data" / "dev_prompts.tsv"
UNKNOWN_WORDS = ("a henley", "a bomber jacket", "a trench coat", "a leotard", "a silk kimono", "swim trunks")
REPEATS = 20


def _dev_rows() -> list[tuple[str, str]]:
    rows = []
    for line in DEV_SET.read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            cells = line.split("\t")
            rows.append((cells[0], cells[1]))
    return rows


def _median_s(fn, items, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        for item in items:
            started = time.perf_counter()
            fn(item)
            times.append(time.perf_counter() - started)
    return statistics.median(times)


def main() -> None:
    from pipeline.errors import UnsupportedGarment
    from pipeline.parse import semantic
    from pipeline.parse.parser import parse_prompt, read_prompt

    rows = _dev_rows()
    garment_rows = [(p, c) for p, c in rows if c != "(refused)"]

    started = time.perf_counter()
    semantic.nearest_example("warm-up")
    model_load_s = time.perf_counter() - started

    def model_only(prompt: str) -> str:
        match = semantic.nearest_category(prompt)
        return "(refused)" if match is None else str(match.category)

    def lexicon_first(prompt: str) -> str:
        try:
            return parse_prompt(prompt).category
        except UnsupportedGarment:
            return "(refused)"

    lexicon_s = _median_s(lexicon_first, [p for p, _ in garment_rows], REPEATS)
    model_s = _median_s(model_only, [p for p, _ in garment_rows], REPEATS)
    fallback_s = _median_s(read_prompt, UNKNOWN_WORDS, 5)
    lexicon_right = sum(lexicon_first(p) == c for p, c in rows)
    model_right = sum(model_only(p) == c for p, c in rows)

    table = [
        ("parser (lexicon path), per prompt", f"{lexicon_s * 1e3:.3f} ms", f"{lexicon_right}/{len(rows)} right"),
        ("baseline: sentence model alone, per prompt", f"{model_s * 1e3:.3f} ms", f"{model_right}/{len(rows)} right"),
        ("parser (fallback path), per prompt", f"{fallback_s * 1e3:.3f} ms", f"{len(UNKNOWN_WORDS)} unknown words"),
        ("sentence model cold load (once per process)", f"{model_load_s:.2f} s", ""),
    ]
    width = max(len(r[0]) for r in table)
    for name, value, note in table:
        print(f"{name:<{width}}  {value:>12}  {note}")
    print(json.dumps({
        "bench": "parse",
        "prompts": len(rows),
        "lexicon_ms_per_prompt": round(lexicon_s * 1e3, 4),
        "model_only_ms_per_prompt": round(model_s * 1e3, 4),
        "fallback_ms_per_prompt": round(fallback_s * 1e3, 4),
        "speedup_vs_model_only": round(model_s / lexicon_s, 2),
        "lexicon_categories_right": lexicon_right,
        "model_only_categories_right": model_right,
        "model_load_s": round(model_load_s, 3),
    }))


if __name__ == "__main__":
    main()
