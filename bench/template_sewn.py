"""``python -m bench.template_sewn``: templates sewn from patterns, per garment kind x seed (issue 16's figures).

For each kind (its example prompt, pipeline.pattern.design.KIND_EXAMPLES) and each extra prompt (``--prompts``) and
each seed: design -> pattern cut for the
reference body -> meshed to the preset's vertex budget -> placed, sewn, relaxed and settled on the cloth engine ->
the template checks (one connected piece with its boundary, the design's openings, smallest angle >= 20 deg,
edge CV, no degenerate faces, no self-intersections, no crossing of the full body (ipctk), clearance, every stitched
pair within 1 mm after settling: the largest such gap is its own column). Baseline,
same run: the same garment asked for again, which the sewing cache hands back (``pipeline.template.sew_cache``; a
fresh cache folder for the run, so the first ask always sews). Warm kernel cache assumed. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

from pipeline.pattern.design import KIND_EXAMPLES as PROMPTS
from pipeline.presets import get_preset


def checks_pass(metrics: dict, budget: int) -> bool:
    """The template checks a sewn garment must pass (the stage raises on most; these are the figures' own test)."""
    return bool(
        metrics["manifold_with_boundary"]
        and metrics["min_angle_deg"] >= 20.0
        and metrics["edge_length_cv"] <= 0.35
        and metrics["degenerate_faces"] == 0
        and metrics["self_intersections"] == 0
        and metrics["min_body_clearance_m"] >= 0.003
        and metrics["vertex_count"] <= budget
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds run: first-seed .. first-seed + seeds - 1")
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--kinds", default=None, help="comma-separated kinds, each sewn from its example prompt "
                        "(default: every kind, or none when --prompts is given)")
    parser.add_argument("--prompts", default="", help="semicolon-separated prompts sewn beside the kinds (their rows "
                        "are labelled by the prompt): components that are no kind of their own, e.g. 'a grey raglan "
                        "sweatshirt'")
    args = parser.parse_args()
    runs = [(kind, PROMPTS[kind]) for kind in (args.kinds.split(",") if args.kinds else [] if args.prompts else PROMPTS)]
    runs += [(prompt.strip(), prompt.strip()) for prompt in args.prompts.split(";") if prompt.strip()]

    from pipeline.body import load_body
    from pipeline.cloth.contact_check import cloth_crosses
    from pipeline.parse.parser import parse_prompt
    from pipeline.template.checks import template_metrics
    from pipeline.template.openings import TemplateError
    from pipeline.template.sewn import sew_template

    os.environ["GARMENTDREAMER_SEW_CACHE_DIR"] = tempfile.mkdtemp(prefix="bench-sewn-")
    body = load_body()
    config = get_preset(args.preset).template
    rows, per_kind, failures = [], {}, []
    for kind, prompt in runs:
        spec = parse_prompt(prompt)
        walls, kept_walls, oks, gaps_mm = [], [], [], []
        for seed in range(args.first_seed, args.first_seed + args.seeds):
            started = time.perf_counter()
            try:
                t = sew_template(spec, seed, config, body)
            except TemplateError as exc:
                failures.append({"kind": kind, "seed": seed, "why": str(exc)})
                oks.append(False)
                rows.append(f"| {kind} | {seed} | failed: {exc} |")
                print(rows[-1], flush=True)
                continue
            wall = time.perf_counter() - started
            labels = [o.label for o in t.openings]
            m = template_metrics(body, t.vertices, t.faces, labels, spec.category)
            crosses = cloth_crosses(t.vertices, t.faces, body.vertices, body.faces)
            ok = checks_pass(m, config.vertex_budget) and not crosses
            if not ok:
                failures.append({"kind": kind, "seed": seed, "why": {k: m[k] for k in (
                    "min_angle_deg", "self_intersections", "min_body_clearance_m", "edge_length_cv")}})
            kept_started = time.perf_counter()
            kept = sew_template(spec, seed, config, body)
            kept_wall = time.perf_counter() - kept_started
            assert kept.metrics["sewn_from_cache"] and (kept.vertices == t.vertices).all()
            walls.append(wall)
            kept_walls.append(kept_wall)
            oks.append(ok)
            gaps_mm.append(t.metrics["settled_max_stitch_gap_m"] * 1000)
            rows.append(
                f"| {kind} | {seed} | {t.pattern.kind} | {len(t.pattern.panels)} | {m['vertex_count']} | {wall:.1f} | "
                f"{kept_wall:.2f} | {m['min_angle_deg']:.1f} | {m['self_intersections']} | "
                f"{'yes' if crosses else 'no'} | {m['min_body_clearance_m'] * 1000:.1f} | {gaps_mm[-1]:.3f} | "
                f"{','.join(sorted(labels))} | "
                f"{'yes' if ok else 'NO'} |"
            )
            print(rows[-1], flush=True)
        per_kind[kind] = {
            "median_wall_s": round(statistics.median(walls), 2) if walls else None,
            "kept_median_wall_s": round(statistics.median(kept_walls), 3) if kept_walls else None,
            "pass": sum(oks), "runs": len(oks),
            "max_stitch_gap_mm": round(max(gaps_mm), 4) if gaps_mm else None,
        }
    print()
    print("| kind | seed | pattern kind | panels | vertices | sew + settle s | kept, asked again s (baseline) | "
          "min angle | self-x | crosses body | min clearance mm | max stitch gap mm | openings | checks |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        print(row)
    runs = sum(k["runs"] for k in per_kind.values())
    passed = sum(k["pass"] for k in per_kind.values())
    walls = [k["median_wall_s"] for k in per_kind.values() if k["median_wall_s"] is not None]
    print(json.dumps({
        "preset": args.preset, "seeds": list(range(args.first_seed, args.first_seed + args.seeds)), "kinds": per_kind, "runs": runs, "passed": passed,
        "success_rate": round(passed / max(runs, 1), 4), "max_median_wall_s": max(walls) if walls else None,
        "failures": failures,
    }, sort_keys=True))


if __name__ == "__main__":
    main()
