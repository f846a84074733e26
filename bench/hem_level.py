"""``python -m bench.hem_level``: does a sewn skirt's hem hang level? Per prompt x seed, sewn and settled on the
reference body (draft), the hem loop's height at its sides (within 30 deg of the side seams) against its centre
front and back (within 30 deg of them), and its whole spread.

Baseline, same run: the same garments cut with a straight hem (the cut before ``skirt.level_hem``: each panel's
hem straight across, so a flared side seam is longer than the centre line). A garment a pattern maker drafts has a
level hem: the sides hang as low as the centre. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import statistics
from contextlib import contextmanager
from unittest import mock

import numpy as np

from pipeline.template.checks import hem_side_rise_m

DEFAULT_PROMPTS = "a blue dress;a flared a-line skirt;a navy wrap skirt;a blue shirt dress;a black midi a-line skirt"


@contextmanager
def straight_hems():
    """The previous cut: every skirt panel's hem straight across."""
    from pipeline.pattern.library import skirt

    def straight(w_hip_m: float, hip_v_m: float, half_sweep_m: float, hem_v_m: float) -> skirt.StraightHem:
        return skirt.StraightHem(half_sweep_m, hem_v_m)

    with mock.patch("pipeline.pattern.library.skirt.level_hem", straight), \
            mock.patch("pipeline.pattern.library.wrap.level_hem", straight):
        yield


def hem_figures(prompt: str, seed: int, config, body) -> tuple[float, float]:
    from pipeline.parse.parser import parse_prompt
    from pipeline.template.sewn import sew_template

    t = sew_template(parse_prompt(prompt), seed, config, body)
    hem = next(o for o in t.openings if o.label == "hem")
    return hem_side_rise_m(t.vertices[np.asarray(hem.loop)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prompts", default=DEFAULT_PROMPTS, help="';'-separated prompts")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--preset", default="draft")
    args = parser.parse_args()

    from pipeline.body import load_body
    from pipeline.presets import get_preset

    body = load_body()
    config = get_preset(args.preset).template
    print("| prompt | seed | straight hem: sides - centre, spread (mm) | level hem: sides - centre, spread (mm) |")
    print("|---|---|---|---|")
    figures: dict[str, dict[str, list[float]]] = {}
    for prompt in [p.strip() for p in args.prompts.split(";") if p.strip()]:
        per = figures.setdefault(prompt, {"straight_side_mm": [], "level_side_mm": [], "straight_spread_mm": [],
                                          "level_spread_mm": []})
        for seed in range(args.seeds):
            with straight_hems():
                s_side, s_spread = hem_figures(prompt, seed, config, body)
            l_side, l_spread = hem_figures(prompt, seed, config, body)
            per["straight_side_mm"].append(round(1000 * s_side, 1))
            per["straight_spread_mm"].append(round(1000 * s_spread, 1))
            per["level_side_mm"].append(round(1000 * l_side, 1))
            per["level_spread_mm"].append(round(1000 * l_spread, 1))
            print(f"| {prompt} | {seed} | {1000 * s_side:+.1f}, {1000 * s_spread:.1f} | "
                  f"{1000 * l_side:+.1f}, {1000 * l_spread:.1f} |", flush=True)
    summary = {prompt: {k: statistics.median(v) for k, v in per.items()} for prompt, per in figures.items()}
    print(json.dumps({"bench": "hem_level", "preset": args.preset, "seeds": args.seeds, "median": summary,
                      "per_seed": figures}))


if __name__ == "__main__":
    main()
