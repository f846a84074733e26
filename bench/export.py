"""``python -m bench.export``: the export stage's parts on open garment-sized meshes at the presets' vertex
budgets (3k / 10k / 25k vertices), each against a baseline measured in the same run:

- garment.glb written by our pygltflib writer vs trimesh's own GLB export of the same mesh;
- garment.obj + .mtl by our writer vs trimesh's OBJ export;
- preview.png: the whole preview (raster at 2x, shading, filter) vs the bare ``pipeline.render.rasterize`` call
  it is built on, at the same resolution; body included (13.7k vertices, from the disk cache);
- the Khronos validator run (node) per file.

Medians of ``--repeats`` runs. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from bench.timing import median_seconds

BUDGETS = (3000, 10000, 25000)


def open_tube(vertex_budget: int) -> tuple[np.ndarray, np.ndarray]:
    """An open cylinder (radius 0.18 m, 0.6 m tall) with about ``vertex_budget`` vertices, square-ish cells."""
    segments = int(round(np.sqrt(vertex_budget * 2 * np.pi * 0.18 / 0.6)))
    rings = max(2, vertex_budget // segments)
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    heights = np.linspace(0.8, 1.4, rings)
    vertices = np.stack(np.broadcast_arrays(0.18 * np.sin(angles)[None, :], heights[:, None],
                                            0.18 * np.cos(angles)[None, :]), axis=-1).reshape(-1, 3)
    r, s = np.meshgrid(np.arange(rings - 1), np.arange(segments), indexing="ij")
    a = (r * segments + s).ravel()
    b = (r * segments + (s + 1) % segments).ravel()
    faces = np.concatenate([np.stack([a, b, b + segments], 1), np.stack([a, b + segments, a + segments], 1)])
    return vertices, faces.astype(np.int64)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.export")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--preview-px", type=int, default=512)
    args = parser.parse_args(argv)

    import torch
    import trimesh

    from pipeline.body import load_body
    from pipeline.export.gltf import build_glb
    from pipeline.export.material import material_for
    from pipeline.export.obj import write_obj
    from pipeline.export.preview import PreviewView, preview_cameras, render_preview
    from pipeline.export.validate import validate_gltf, validator_available
    from pipeline.parse.parser import parse_prompt
    from pipeline.render import rasterize

    material = material_for(parse_prompt("a red cotton t-shirt"))
    body = load_body()
    tmp = Path(tempfile.mkdtemp(prefix="bench-export-"))
    results: dict[str, dict[str, float]] = {}
    rows = []
    for budget in BUDGETS:
        vertices, faces = open_tube(budget)
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        extras = {"openings": []}
        ours_glb = median_seconds(lambda: build_glb(vertices=vertices, faces=faces, material=material,
                                               node_extras=extras, generator="bench"), args.repeats)
        trimesh_glb = median_seconds(lambda: mesh.export(file_type="glb"), args.repeats)
        ours_obj = median_seconds(lambda: write_obj(tmp / "g.obj", tmp / "g.mtl", vertices, faces, material), args.repeats)
        trimesh_obj = median_seconds(lambda: mesh.export(file_type="obj", include_normals=True), args.repeats)

        render_preview(vertices, faces, material.base_color_srgb, body.vertices, body.faces, args.preview_px)
        preview_s = median_seconds(lambda: render_preview(vertices, faces, material.base_color_srgb, body.vertices,
                                                     body.faces, args.preview_px), args.repeats)
        all_v = torch.from_numpy(np.concatenate([vertices, body.vertices])).float()
        all_f = torch.from_numpy(np.concatenate([faces, body.faces + len(vertices)]))
        cameras = preview_cameras(vertices, args.preview_px, PreviewView())
        raster_s = median_seconds(lambda: rasterize(all_v, all_f, cameras=cameras), args.repeats)

        glb_path = tmp / "g.glb"
        glb_path.write_bytes(build_glb(vertices=vertices, faces=faces, material=material, node_extras=extras,
                                       generator="bench"))
        validate_s = median_seconds(lambda: validate_gltf(glb_path), 3) if validator_available() else float("nan")
        results[str(budget)] = {
            "vertices": int(len(vertices)),
            "faces": int(len(faces)),
            "glb_s": ours_glb,
            "glb_trimesh_s": trimesh_glb,
            "obj_s": ours_obj,
            "obj_trimesh_s": trimesh_obj,
            "preview_s": preview_s,
            "rasterize_only_s": raster_s,
            "validate_s": validate_s,
            "glb_bytes": glb_path.stat().st_size,
            "trimesh_glb_bytes": len(mesh.export(file_type="glb")),
        }
        rows.append((budget, len(vertices), len(faces), ours_glb, trimesh_glb, ours_obj, trimesh_obj, preview_s,
                     raster_s, validate_s))

    header = ("budget", "verts", "faces", "glb s", "trimesh glb", "obj s", "trimesh obj", "preview s",
              "raster only", "validate s")
    print("  ".join(f"{h:>11}" for h in header))
    for row in rows:
        print("  ".join(f"{v:>11}" if isinstance(v, int) else f"{v:>11.4f}" for v in row))
    figures = {
        "bench": "export",
        "preview_px": args.preview_px,
        "by_budget": {k: {n: (round(x, 5) if isinstance(x, float) else x) for n, x in v.items()}
                      for k, v in results.items()},
        "glb_ratio_vs_trimesh": {k: round(v["glb_s"] / v["glb_trimesh_s"], 3) for k, v in results.items()},
        "obj_ratio_vs_trimesh": {k: round(v["obj_s"] / v["obj_trimesh_s"], 3) for k, v in results.items()},
        "preview_ratio_vs_rasterize": {k: round(v["preview_s"] / v["rasterize_only_s"], 3)
                                       for k, v in results.items()},
    }
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
