"""``python -m bench.offshoulder_settle``: where an off-shoulder neckline settles, per prompt x seed (BENCHMARKS.md,
"The off-shoulder neckline"): the figures tests/sewing/test_tops.py asserts on seed 0, over more seeds.

Per row: vertices over the top of the shoulder line (|x| 0.08-0.20 m, within 3 cm of its height), the casing's
highest point over the arms (|x| > 0.2 m) and how far out it reaches (the nearer of the two arms), the front's top at
the centre, how far the front's and the back's tops settle under their cut at the centre, and the casing's stretch
over its cut length.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from pipeline.presets import get_preset

ARM_X_M = 0.2
"""Casing points farther than this from the mid-plane are over the upper arms (the armpit is at |x| 0.157 m)."""


def casing_row(prompt: str, seed: int, t, body) -> str:
    """One table row for the sewn off-shoulder template ``t``."""
    from tests.sewing.panels import neck_edge_sag_m, over_the_shoulders

    g = t.sewn.garment
    i = t.pattern.panel_index("casing")
    casing = t.pattern.panels[i]
    offsets = np.cumsum([0] + [len(m.uv_m) for m in t.sewn.meshes])
    local = np.concatenate([t.sewn.meshes[i].edge_vertices[k] for k, e in enumerate(casing.edges)
                            if e.label.startswith("join")])
    base = g.vertices_m[g.vertex_map[offsets[i] + np.unique(local)]]
    arms = [base[side * base[:, 0] > ARM_X_M] for side in (1.0, -1.0)]
    reach = min(float(np.abs(a[:, 0]).max()) for a in arms)
    front = base[(np.abs(base[:, 0]) < 0.04) & (base[:, 2] > body.landmarks["chest"][2])]
    cut_m = casing.edge_length_m([e.label for e in casing.edges].index("neck"))
    neck = next(o for o in t.openings if o.label == "neck")
    return (f"| {prompt} | {seed} | {over_the_shoulders(body, g.vertices_m)} | "
            f"{max(float(a[:, 1].max()) for a in arms):.3f} | {reach:.3f} | {float(front[:, 1].min()):.3f} | "
            f"{1000 * neck_edge_sag_m(t, 'front'):.0f} / {1000 * neck_edge_sag_m(t, 'back'):.0f} | "
            f"{100 * (neck.perimeter_m / cut_m - 1):.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prompts", default="a white off-shoulder blouse;a black off-the-shoulder dress")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--preset", default="draft")
    args = parser.parse_args()

    from pipeline.body import load_body
    from pipeline.parse.parser import parse_prompt
    from pipeline.template.sewn import sew_template

    body = load_body()
    config = get_preset(args.preset).template
    print("| prompt | seed | over the shoulders | casing over the arms, highest m | reaches |x| m | front's top m | "
          "front / back sag mm | casing stretch % |")
    print("|---|---|---|---|---|---|---|---|")
    for prompt in (p.strip() for p in args.prompts.split(";") if p.strip()):
        spec = parse_prompt(prompt)
        for seed in range(args.seeds):
            print(casing_row(prompt, seed, sew_template(spec, seed, config, body), body), flush=True)


if __name__ == "__main__":
    main()
