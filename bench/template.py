"""``python -m bench.template``: seconds per template per category with the body cached, and every preset's checks.

For each category (both dress variants) the draft template is built 3 times (median wall and CPU seconds); the
standard and high presets are built once each to show the vertex budget and the checks hold there too.
Baseline, same run: the library step at the core of a template, gpytoolbox's Botsch-Kobbelt remesh of the same
cut t-shirt surface at the same edge length (boundary left fixed), timed alone.

Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from pipeline.parse.spec import GarmentSpec, NamedColor
from pipeline.presets import get_preset

CASES: dict[str, tuple[str, dict]] = {
    "t-shirt": ("t-shirt", dict(sleeve_length="short")),
    "long-sleeve shirt": ("long-sleeve shirt", dict(sleeve_length="long")),
    "tank top": ("tank top", dict(sleeve_length="none")),
    "hoodie": ("hoodie", dict(sleeve_length="long", fit="loose")),
    "dress (sleeveless)": ("dress", dict(sleeve_length="none", length="knee")),
    "dress (sleeved, floor)": ("dress", dict(sleeve_length="short", length="floor")),
    "skirt": ("skirt", dict(length="mini")),
    "trousers": ("trousers", dict(length="ankle")),
    "shorts": ("shorts", dict(length="mini")),
    "jumpsuit": ("jumpsuit", dict(sleeve_length="short", length="ankle")),
}


def make_spec(category: str, fields: dict) -> GarmentSpec:
    values = dict(
        prompt=f"a {category}", category=category, colors=(NamedColor("red", (0.8, 0.1, 0.1)),),
        material="cotton", pattern="solid", details=(), sleeve_length="none", length="hip", fit="regular",
    )
    values.update(fields)
    return GarmentSpec(**values)


def timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def checks_pass(metrics: dict, budget: int) -> bool:
    return bool(
        metrics["manifold_with_boundary"]
        and metrics["min_angle_deg"] >= 20.0
        and metrics["edge_length_cv"] <= 0.35
        and metrics["degenerate_faces"] == 0
        and metrics["self_intersections"] == 0
        and metrics["min_body_clearance_m"] >= 0.003
        and metrics["vertex_count"] <= budget
    )


def baseline_remesh_seconds(body, repeats: int) -> float:
    """The plain library remesh of the cut t-shirt surface (boundary fixed), as our template build uses it."""
    import gpytoolbox

    from pipeline.geometry.quality import face_areas_m2
    from pipeline.template.build import _extract_surface, edge_length_for_budget
    from pipeline.template.openings import cut_openings
    from pipeline.template.params import derive_params

    config = get_preset("draft").template
    params = derive_params(make_spec("t-shirt", dict(sleeve_length="short")), body, 0, config)
    verts, faces = cut_openings(*_extract_surface(params, body, config), params, body)
    edge = edge_length_for_budget(float(face_areas_m2(verts, faces).sum()), config.vertex_budget)
    times = []
    for _ in range(repeats):
        _, wall, _ = timed(
            lambda: gpytoolbox.remesh_botsch(verts, faces.astype(np.int32), i=config.remesh_iterations, h=edge)
        )
        times.append(wall)
    return statistics.median(times)


def distance_query_seconds(body, count: int, baseline_count: int) -> dict:
    """signed_distance_to_body on ``count`` points near the skin, against trimesh's signed distance (same run,
    on ``baseline_count`` of the points, scaled up: it is far slower) as the baseline."""
    import trimesh

    from pipeline.body import signed_distance_to_body

    rng = np.random.default_rng(0)
    points = body.vertices[rng.integers(0, len(body.vertices), count)] + rng.normal(scale=0.02, size=(count, 3))
    body.distance_query()  # build the trees outside the timing, as a stage does once per body
    ours, wall, cpu = timed(lambda: signed_distance_to_body(body, points))
    mesh = trimesh.Trimesh(body.vertices, body.faces, process=False)
    theirs, base_wall, _ = timed(lambda: trimesh.proximity.signed_distance(mesh, points[:baseline_count]))
    # trimesh counts inside as positive; compare magnitudes, and signs after flipping its convention
    agree = float(np.max(np.abs(np.abs(ours[:baseline_count]) - np.abs(theirs))))
    same_side = float(np.mean(np.sign(ours[:baseline_count]) == -np.sign(theirs)))
    return {
        "points": count,
        "ours_s": round(wall, 4),
        "ours_cpu_s": round(cpu, 4),
        "trimesh_s_for_same_count": round(base_wall * count / baseline_count, 2),
        "speedup": round(base_wall * count / baseline_count / wall, 1),
        "max_abs_difference_m": agree,
        "same_side_fraction": same_side,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--presets", default="draft,standard,high")
    args = parser.parse_args()

    from pipeline.body import load_body
    from pipeline.template.build import build_template
    from pipeline.template.checks import template_metrics

    (body, load_wall, _) = timed(load_body)
    body.distance_grid()
    build_template(make_spec("t-shirt", dict(sleeve_length="short")), 0, get_preset("draft").template, body)  # warm
    baseline = baseline_remesh_seconds(body, args.repeats)

    rows, figures = [], {"baseline_remesh_s": round(baseline, 4), "body_load_s": round(load_wall, 4)}
    figures["signed_distance"] = distance_query_seconds(body, 25000, 2000)
    sd = figures["signed_distance"]
    print(
        f"signed_distance_to_body, {sd['points']} points near the skin: {sd['ours_s']:.3f} s wall, "
        f"{sd['ours_cpu_s']:.3f} s CPU; baseline "
        f"trimesh.proximity.signed_distance: {sd['trimesh_s_for_same_count']:.1f} s for as many (timed on 2000), "
        f"{sd['speedup']:.0f}x; largest |distance| difference "
        f"{sd['max_abs_difference_m']:.1e} m; same inside/outside for {100 * sd['same_side_fraction']:.1f}%",
        flush=True,
    )
    all_ok = True
    for preset in args.presets.split(","):
        config = get_preset(preset).template
        repeats = args.repeats if preset == "draft" else 1
        per_case = {}
        for name, (category, fields) in CASES.items():
            spec = make_spec(category, fields)
            walls, cpus = [], []
            for _ in range(repeats):
                template, wall, cpu = timed(lambda: build_template(spec, 0, config, body))
                walls.append(wall)
                cpus.append(cpu)
            labels = [o.label for o in template.openings]
            m = template_metrics(body, template.vertices, template.faces, labels, category)
            ok = checks_pass(m, config.vertex_budget)
            all_ok &= ok
            wall, cpu = statistics.median(walls), statistics.median(cpus)
            per_case[name] = {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "vertices": m["vertex_count"], "ok": ok}
            rows.append(
                f"| {preset} | {name} | {wall:.2f} | {cpu:.2f} | {wall / baseline:.1f} | {m['vertex_count']} / "
                f"{config.vertex_budget} | {m['min_angle_deg']:.1f} | {m['edge_length_cv']:.3f} | "
                f"{m['min_body_clearance_m'] * 1000:.1f} | {(m['fit_zone_median_clearance_m'] or 0) * 1000:.1f} | "
                f"{'yes' if ok else 'NO'} |"
            )
            print(rows[-1], flush=True)
        figures[preset] = per_case
    print()
    print(f"baseline (gpytoolbox remesh of the cut t-shirt, draft edge, alone): {baseline:.3f} s wall")
    print("| preset | case | wall s | CPU s | wall / baseline | vertices / budget | min angle | edge CV | "
          "min clearance mm | fit-zone median mm | checks |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        print(row)
    draft = figures.get("draft", {})
    if draft:
        figures["draft_max_wall_s"] = max(c["wall_s"] for c in draft.values())
        figures["draft_median_wall_s"] = statistics.median(c["wall_s"] for c in draft.values())
        figures["draft_median_cpu_s"] = statistics.median(c["cpu_s"] for c in draft.values())
    figures["all_checks_pass"] = bool(all_ok)
    print(json.dumps(figures, sort_keys=True))


if __name__ == "__main__":
    main()
