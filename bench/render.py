"""``python -m bench.render``: the differentiable renderers, forward + backward, against same-run baselines.

Per-step workloads of the stages (issues 5-7), each against the previous implementation (``bench/_render_previous``,
the renderer as of commit 9d0b624) in the same run, repeats interleaved so that load changes hit both alike:
- splats: 12k and 20k Gaussians at 64 / 128 / 192 px (the draft schedule), 36k at 320 px (standard's last size),
  one view, loss on RGB + alpha + depth + normal;
- deformer: a ~10k-vertex open garment-like mesh (a flared, folded skirt tube), 4 views at 96 px: rasterize,
  antialiased mask, vertex normals, normals and positions at the covered pixels, loss on all.
Medians of ``--repeats`` runs after warm-up; wall and process CPU seconds.

Workloads (issue 3), with their external baselines (skipped with ``--quick``):
Medians of 7 runs after warm-up for ours, 2 for Mitsuba, 1 for the pure-torch twins (minutes each here).
- 3DGS: 20k Gaussians on a garment-sized shell, one 256^2 view, RGB + alpha + depth + normal, loss on all four;
  baseline: ``render_gaussians_reference`` (pure torch, dense per 16-row band, checkpointed), same scene.
- mesh: a 10k-face closed surface, 8 views at 256^2: rasterize, interpolate positions + normals, antialiased
  mask, loss on all; baseline: Mitsuba 3 ``llvm_ad_rgb`` with ``direct_projective`` (primary silhouettes) when
  it imports (also reported: the same pipeline with the dense pure-torch z-buffer twin, tiled, in place of the
  numba one; it is the baseline when Mitsuba is absent).
Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

if "torch" not in sys.modules:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # see pipeline/render/_threads.py
# drjit's LLVM backend needs libLLVM; Debian's libllvm19 puts it here.
_DEBIAN_LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
if os.path.exists(_DEBIAN_LLVM):
    os.environ.setdefault("DRJIT_LIBLLVM_PATH", _DEBIAN_LLVM)

import numpy as np  # noqa: E402
import torch  # noqa: E402
import trimesh  # noqa: E402

from pipeline.render import antialias, interpolate, mesh_topology, orbit_cameras, rasterize, vertex_normals  # noqa: E402
from pipeline.render.gaussians import render_gaussians, render_gaussians_reference  # noqa: E402
from pipeline.render.mesh_raster import Raster, perspective_barycentrics  # noqa: E402
from pipeline.render.mesh_reference import zbuffer_faces_reference  # noqa: E402

from bench._render_previous import (  # noqa: E402
    antialias_previous,
    interpolate_previous,
    rasterize_previous,
    render_gaussians_previous,
    vertex_normals_previous,
)
from bench.timing import median_seconds  # noqa: E402

SIZE_PX = 256
N_GAUSSIANS = 20_000
MESH_VIEWS = 8
REPEATS = 7
BASELINE_REPEATS = 2


def gaussian_scene(seed: int = 0, n: int = N_GAUSSIANS, size_px: int = SIZE_PX, distance_m: float = 2.2,
                   fov_deg: float = 45.0):
    """``n`` Gaussians on an ellipsoidal shell (a garment's size, metres) and one camera."""
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    means = dirs * np.array([0.35, 0.5, 0.25]) * rng.uniform(0.95, 1.05, (n, 1))
    params = [
        torch.tensor(means, dtype=torch.float32),
        torch.tensor(rng.normal(size=(n, 4)), dtype=torch.float32),
        torch.tensor(rng.uniform(0.004, 0.02, (n, 3)), dtype=torch.float32),
        torch.tensor(rng.uniform(0.3, 0.95, n), dtype=torch.float32),
        torch.tensor(rng.uniform(0, 1, (n, 3)), dtype=torch.float32),
    ]
    cameras = orbit_cameras(15.0, 30.0, distance_m, fov_deg, size_px)
    return params, cameras


def gaussian_step(render, params, cameras) -> None:
    leaves = [p.clone().requires_grad_(True) for p in params]
    out = render(*leaves, cameras, background=(1.0, 1.0, 1.0))
    loss = out["rgb"].square().mean() + out["alpha"].mean() + out["depth"].mean() + out["normal"].square().mean()
    loss.backward()


def mesh_scene():
    """A 10k-face ellipsoid (UV sphere) and 8 cameras around it."""
    sphere = trimesh.creation.uv_sphere(radius=0.4, count=[37, 70])  # 10080 faces
    verts = torch.tensor(sphere.vertices * np.array([1.0, 1.4, 0.8]), dtype=torch.float32)
    faces = torch.tensor(sphere.faces)
    cameras = orbit_cameras(np.repeat([-30.0, 30.0], 4), np.tile([0.0, 90.0, 180.0, 270.0], 2) + np.repeat([0, 45], 4),
                            2.2, 45.0, SIZE_PX)
    return verts, faces, cameras


def _tiled_reference_raster(verts_world, faces, cameras) -> Raster:
    """The dense torch z-buffer twin, 32x32 tiles at a time with triangle culling, then the same barycentrics."""
    clip = cameras.to_clip(verts_world)
    h, w = cameras.height, cameras.width
    face_id = torch.full((len(cameras), h, w), -1, dtype=torch.int64)
    with torch.no_grad():
        ndc = clip[..., :2] / clip[..., 3:]
        sx, sy = (ndc[..., 0] + 1) * 0.5 * w, (ndc[..., 1] + 1) * 0.5 * h
        for b in range(len(cameras)):
            fx, fy = sx[b][faces], sy[b][faces]  # [F, 3] pixel corners
            for r0 in range(0, h, 32):
                for c0 in range(0, w, 32):
                    near = ((fx.max(1).values >= c0) & (fx.min(1).values <= c0 + 32)
                            & (fy.max(1).values >= r0) & (fy.min(1).values <= r0 + 32))
                    ids = torch.nonzero(near).squeeze(1)
                    if len(ids) == 0:
                        continue
                    local = zbuffer_faces_reference(clip[b:b + 1], faces[ids], h, w, window=(r0, c0, 32, 32))[0]
                    face_id[b, r0:r0 + 32, c0:c0 + 32] = torch.where(local >= 0, ids[local.clamp(min=0)], -1)
    fg_index = torch.nonzero(face_id.reshape(-1) >= 0).squeeze(1)
    fg_face = face_id.reshape(-1)[fg_index]
    fg_bary = perspective_barycentrics(clip, faces, fg_index, fg_face, h, w)
    return Raster(face_id=face_id, verts_clip=clip, faces=faces, fg_index=fg_index, fg_face=fg_face, fg_bary=fg_bary)


def mesh_step(verts, faces, cameras, topology, raster_fn, normals_fn=vertex_normals, antialias_fn=antialias,
              interpolate_fn=interpolate) -> None:
    v = verts.clone().requires_grad_(True)
    raster = raster_fn(v, faces, cameras)
    normals = normals_fn(v, faces)
    shaded = interpolate_fn(torch.cat([v, normals], dim=-1), raster)
    image = torch.cat([shaded, raster.coverage[..., None]], dim=-1)
    out = antialias_fn(image, raster, topology=topology)
    out.square().mean().backward()


def garment_mesh(rows: int = 70, cols: int = 144):
    """An open, flared skirt tube with 12 folds (``rows * cols`` vertices), 0.55 m long, both ends open."""
    t = np.linspace(0.0, 1.0, rows)[:, None]
    angle = np.linspace(0.0, 2 * np.pi, cols, endpoint=False)[None]
    radius = 0.16 + 0.14 * t + 0.012 * np.sin(12 * angle) * t
    verts = np.stack(np.broadcast_arrays(radius * np.cos(angle), 0.27 - 0.55 * t, radius * np.sin(angle)), -1)
    grid = np.arange(rows * cols).reshape(rows, cols)
    a, b = grid[:-1], np.roll(grid, -1, axis=1)[:-1]
    c, d = grid[1:], np.roll(grid, -1, axis=1)[1:]
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    return torch.tensor(verts.reshape(-1, 3), dtype=torch.float32), torch.tensor(faces)


def deformer_step(verts, faces, cameras, topology, raster_fn, normals_fn, antialias_fn) -> None:
    """One deformer render (as ``pipeline.deform.render_ops.render_geometry`` with shading): antialiased mask,
    unit normals and positions at the covered pixels; a loss on all three; backward."""
    v = verts.clone().requires_grad_(True)
    raster = raster_fn(v, faces, cameras)
    mask = antialias_fn(raster.coverage[..., None], raster, topology=topology)[..., 0]
    corners = raster.faces[raster.fg_face].reshape(-1)
    bary = raster.fg_bary[..., None]
    normals = (bary * torch.index_select(normals_fn(v, faces), 0, corners).reshape(-1, 3, 3)).sum(1)
    normals = normals / normals.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    positions = (bary * torch.index_select(v, 0, corners).reshape(-1, 3, 3)).sum(1)
    (mask.square().mean() + normals.square().sum() * 1e-3 + positions.sum() * 1e-3).backward()


def paired_seconds(ours, previous, repeats: int) -> dict[str, float]:
    """Median wall and CPU seconds of ``ours`` and ``previous``, run alternately after one warm-up each."""
    ours(), previous()
    times: dict[str, list[float]] = {"ours_s": [], "ours_cpu_s": [], "previous_s": [], "previous_cpu_s": []}
    for _ in range(repeats):
        for name, step in (("ours", ours), ("previous", previous)):
            started, cpu_started = time.perf_counter(), time.process_time()
            step()
            times[f"{name}_s"].append(time.perf_counter() - started)
            times[f"{name}_cpu_s"].append(time.process_time() - cpu_started)
    out = {key: statistics.median(values) for key, values in times.items()}
    out["ratio"] = out["previous_s"] / out["ours_s"]
    out["cpu_ratio"] = out["previous_cpu_s"] / out["ours_cpu_s"]
    return out


SPLATS_SIZES = ((12_000, 64), (12_000, 128), (12_000, 192), (20_000, 64), (20_000, 128), (20_000, 192),
                (36_000, 320))
DEFORM_VIEWS, DEFORM_PX = 4, 96


def stage_rows(repeats: int) -> list[dict]:
    """The splats and deformer per-step workloads, ours against the previous implementation."""
    rows = []
    for n, px in SPLATS_SIZES:
        params, cameras = gaussian_scene(n=n, size_px=px, distance_m=1.9, fov_deg=40.0)
        figures = paired_seconds(lambda: gaussian_step(render_gaussians, params, cameras),
                                 lambda: gaussian_step(render_gaussians_previous, params, cameras), repeats)
        rows.append({"workload": f"splats {n // 1000}k @{px}^2 fwd+bwd", **figures})
    verts, faces = garment_mesh()
    cameras = orbit_cameras([20.0, -10.0, 0.0, 35.0], [0.0, 90.0, 200.0, 300.0], 1.6, 40.0, DEFORM_PX)
    topology = mesh_topology(faces)

    def numba_raster(v, f, c):
        return rasterize(v, f, cameras=c)

    figures = paired_seconds(
        lambda: deformer_step(verts, faces, cameras, topology, numba_raster, vertex_normals, antialias),
        lambda: deformer_step(verts, faces, cameras, topology, rasterize_previous, vertex_normals_previous,
                              antialias_previous), repeats)
    rows.append({"workload": f"deformer {len(verts) // 1000}k verts x {DEFORM_VIEWS} @{DEFORM_PX}^2 fwd+bwd",
                 **figures})
    return rows


def _mitsuba_mesh_step():
    """Mitsuba 3 ``llvm_ad_rgb`` silhouette-gradient render of the same mesh and views, or None if unavailable."""
    try:
        import drjit as dr
        import mitsuba as mi

        mi.set_variant("llvm_ad_rgb")
    except Exception:  # noqa: BLE001 - a missing libLLVM raises from deep inside drjit
        return None
    verts, faces, cameras = mesh_scene()
    mesh = mi.Mesh("garment", vertex_count=len(verts), face_count=len(faces), has_vertex_normals=False)
    params_mesh = mi.traverse(mesh)
    params_mesh["vertex_positions"] = dr.ravel(mi.Point3f(*verts.numpy().T.astype(np.float32)))
    params_mesh["faces"] = dr.ravel(mi.Vector3u(*faces.numpy().T.astype(np.uint32)))
    params_mesh.update()
    sensors = []
    for c in cameras.centers.numpy():
        sensors.append(mi.load_dict({
            "type": "perspective", "fov": 45.0, "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=c.tolist(), target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": SIZE_PX, "height": SIZE_PX, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": 1},
        }))
    scene = mi.load_dict({"type": "scene", "integrator": {"type": "direct_projective", "sppi": 0},
                          "emitter": {"type": "constant"}, "garment": mesh})
    params = mi.traverse(scene)
    key = "garment.vertex_positions"
    base = mi.Float(params[key])

    def step() -> None:
        offset = dr.zeros(mi.Float, dr.width(base))
        dr.enable_grad(offset)
        params[key] = base + offset
        params.update()
        loss = mi.Float(0.0)
        for sensor in sensors:
            image = mi.render(scene, params, sensor=sensor, spp=1)
            loss += dr.mean(dr.square(image), axis=None)
        dr.backward(loss)
        dr.grad(offset).numpy()

    return step


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.render")
    parser.add_argument("--quick", action="store_true",
                        help="only the stage workloads against the previous implementation (no pure-torch or Mitsuba)")
    parser.add_argument("--repeats", type=int, default=REPEATS)
    parser.add_argument("--splats-stage", action="store_true",
                        help="also run the draft splats stage end to end with ours and with the previous renderer")
    parser.add_argument("--deform-stage", default="", metavar="CATEGORY",
                        help="also run the draft deform stage on bench.deform's known-garment case of CATEGORY "
                             "(e.g. t-shirt) with ours and with the previous renderer")
    args = parser.parse_args(argv)
    torch.manual_seed(0)
    load_start = os.getloadavg()[0]
    rows = stage_rows(args.repeats)
    print(f"{'workload':<40} {'ours s':>8} {'cpu s':>7} {'previous s':>10} {'cpu s':>7} {'ratio':>6} {'cpu ratio':>9}")
    for row in rows:
        print(f"{row['workload']:<40} {row['ours_s']:8.4f} {row['ours_cpu_s']:7.4f} {row['previous_s']:10.4f} "
              f"{row['previous_cpu_s']:7.4f} {row['ratio']:6.2f} {row['cpu_ratio']:9.2f}")
    figures: dict = {"stage_rows": [{k: (round(v, 4) if isinstance(v, float) else v) for k, v in row.items()}
                                    for row in rows]}
    if args.splats_stage:
        figures["splats_stage"] = splats_stage_runs()
        for row in figures["splats_stage"]["initial_step"]:
            print(f"{row['workload']:<40} {row['ours_s']:8.4f} {row['ours_cpu_s']:7.4f} {row['previous_s']:10.4f} "
                  f"{row['previous_cpu_s']:7.4f} {row['ratio']:6.2f} {row['cpu_ratio']:9.2f}")
        print(json.dumps({"splats_stage": figures["splats_stage"]}))
    if args.deform_stage:
        figures["deform_stage"] = deform_stage_runs(args.deform_stage)
        print(json.dumps({"deform_stage": figures["deform_stage"]}))
    if not args.quick:
        figures.update(external_baselines(args.repeats))
    figures.update({
        "load_average_1min_start": round(load_start, 1),
        "load_average_1min": round(os.getloadavg()[0], 1),
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", ""),
        "machine": f"{platform.machine()} {os.cpu_count()} cores",
    })
    print(json.dumps(figures))


def splats_stage_runs(preset: str = "draft") -> dict:
    """The splats stage through the runner on the splats tests' cone skirt, with ours and with the previous
    renderer patched into the stage's modules (training loop and output views), one run each."""
    import importlib.util
    import tempfile
    from pathlib import Path

    import pipeline.splats.optimize as optimize
    import pipeline.splats.views as views
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    helper = Path(__file__).resolve().parents[1] / "tests" / "splats" / "conftest.py"
    spec = importlib.util.spec_from_file_location("splats_test_fixtures", helper)
    fixtures = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fixtures)
    out = {"initial_step": splats_initial_steps(fixtures)}
    for name, renderer in (("ours", render_gaussians), ("previous", render_gaussians_previous)):
        optimize.render_gaussians, views.render_gaussians = renderer, renderer
        try:
            with tempfile.TemporaryDirectory() as folder:
                fixtures.write_template_folder(Path(folder))
                started, cpu_started = time.perf_counter(), time.process_time()
                result = run_one_stage(get_stage("splats"), Path(folder),
                                       JobParams(prompt="a red striped skirt", seed=0, preset=preset))
                out[name] = {"stage_s": round(time.perf_counter() - started, 2),
                             "stage_cpu_s": round(time.process_time() - cpu_started, 2),
                             "per_iter_s": result.metrics["seconds_per_iteration"],
                             "psnr_db": result.metrics["heldout_psnr_db"], "mask_iou": result.metrics["mask_iou"]}
        finally:
            optimize.render_gaussians, views.render_gaussians = render_gaussians, render_gaussians
    return out


def splats_initial_steps(fixtures, repeats: int = 7) -> list[dict]:
    """One draft training view of the stage's own initial Gaussians (12k on the cone skirt) at each scheduled
    size: render + the embedded guide's loss + backward, ours against the previous renderer."""
    import tempfile
    from pathlib import Path

    from pipeline.guidance.base import RenderedViews
    from pipeline.guidance.embedded.guide import EmbeddedGuidance
    from pipeline.presets import get_preset
    from pipeline.render.cameras import paper_views
    from pipeline.splats.optimize import Framing
    from pipeline.splats.stage import initial_gaussians, load_scene

    config = get_preset("draft").splats
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        fixtures.write_template_folder(Path(folder))
        scene = load_scene(Path(folder), 0)
        guide = EmbeddedGuidance(scene)
        gaussians = initial_gaussians(scene, guide, config, 0)
        leaves = [t.detach().clone().requires_grad_(True) for t in
                  (gaussians.means, gaussians.quats, gaussians.scales, gaussians.opacities, gaussians.colors)]
        framing = Framing.of(np.asarray(scene.vertices_m), config.fov_deg)
        for px in dict.fromkeys(config.resolution_schedule_px):
            cams = paper_views(framing.distance_m, config.fov_deg, int(px), target=framing.center_m)[[8]]
            guide.render_targets(cams, guide.options.train_supersample)

            def step(renderer) -> None:
                out = renderer(*leaves, cams, guide.background_rgb)
                guide.loss(RenderedViews(cams, out["rgb"], out["alpha"], out["normal"]), 0.5).total.backward()
                for leaf in leaves:
                    leaf.grad = None

            figures = paired_seconds(lambda: step(render_gaussians), lambda: step(render_gaussians_previous),
                                     repeats)
            rows.append({"workload": f"draft step, {len(leaves[0]) // 1000}k initial Gaussians @{px}^2",
                         **{k: round(v, 4) for k, v in figures.items()}})
    return rows


def deform_stage_runs(category: str, preset: str = "draft") -> dict:
    """The deform stage on ``bench.deform``'s case (real template, known detailed garment rendered to the 24 views),
    with ours and with the previous renderer patched into ``pipeline.deform.render_ops``, one run each."""
    import shutil
    import tempfile
    from pathlib import Path

    import pipeline.deform.render_ops as render_ops
    from bench.deform import make_case
    from pipeline.deform.stage import run_deform
    from pipeline.stage import JobParams, StageContext

    def previous_rasterize(verts_world, faces, cameras=None):
        return rasterize_previous(verts_world, faces, cameras)

    ops = {"ours": (rasterize, antialias, vertex_normals),
           "previous": (previous_rasterize, antialias_previous, vertex_normals_previous)}
    out = {}
    with tempfile.TemporaryDirectory() as case_dir:
        make_case(category, preset, Path(case_dir))
        for name, (raster_fn, antialias_fn, normals_fn) in ops.items():
            render_ops.rasterize, render_ops.antialias, render_ops.vertex_normals = raster_fn, antialias_fn, normals_fn
            try:
                with tempfile.TemporaryDirectory() as folder:
                    for file in ("template.ply", "template.openings.json", "views.npz"):
                        shutil.copy(Path(case_dir) / file, Path(folder) / file)
                    ctx = StageContext(workdir=Path(folder), params=JobParams("bench", seed=0, preset=preset))
                    started, cpu_started = time.perf_counter(), time.process_time()
                    metrics = run_deform(ctx).metrics
                    out[name] = {"stage_s": round(time.perf_counter() - started, 2),
                                 "stage_cpu_s": round(time.process_time() - cpu_started, 2),
                                 "coarse_s": metrics.get("coarse_seconds"), "fine_s": metrics.get("fine_seconds")}
            finally:
                render_ops.rasterize, render_ops.antialias, render_ops.vertex_normals = ops["ours"]
    return out


def external_baselines(repeats: int) -> dict:
    """The issue-3 workloads: ours, the previous implementation, the pure-torch twins and Mitsuba 3."""
    params, cameras = gaussian_scene()
    gs = paired_seconds(lambda: gaussian_step(render_gaussians, params, cameras),
                        lambda: gaussian_step(render_gaussians_previous, params, cameras), repeats)
    # The dense reference takes minutes on 2 cores: one run, no warm-up (it has no compile step).
    gs_base_s = median_seconds(lambda: gaussian_step(render_gaussians_reference, params, cameras), 1)

    verts, faces, mesh_cameras = mesh_scene()
    topology = mesh_topology(faces)

    def numba_raster(v, f, c):
        return rasterize(v, f, cameras=c)

    mesh = paired_seconds(
        lambda: mesh_step(verts, faces, mesh_cameras, topology, numba_raster),
        lambda: mesh_step(verts, faces, mesh_cameras, topology, rasterize_previous, vertex_normals_previous,
                          antialias_previous, interpolate_previous), repeats)
    mesh_torch_s = median_seconds(
        lambda: mesh_step(verts, faces, mesh_cameras, topology, _tiled_reference_raster), 1)
    mitsuba_step = _mitsuba_mesh_step()
    if mitsuba_step is not None:
        mesh_baseline = "mitsuba3 llvm_ad_rgb direct_projective"
        mesh_base_s = median_seconds(mitsuba_step, BASELINE_REPEATS, warmup=1)
    else:
        mesh_baseline = "pure-torch tiled z-buffer twin + same interpolate/antialias"
        mesh_base_s = mesh_torch_s

    rows = [
        ("3DGS 20k @256^2 fwd+bwd", "numba (ours)", gs["ours_s"]),
        ("", "previous numba (9d0b624)", gs["previous_s"]),
        ("", "pure-torch reference", gs_base_s),
        (f"mesh {len(faces)} faces x {MESH_VIEWS} views @256^2 + AA fwd+bwd", "numba (ours)", mesh["ours_s"]),
        ("", "previous numba (9d0b624)", mesh["previous_s"]),
        ("", mesh_baseline, mesh_base_s),
        ("", "pure-torch z-buffer twin (1 run)", mesh_torch_s),
    ]
    print(f"{'workload':<52} {'implementation':<42} {'median s':>9}")
    for workload, impl, seconds in rows:
        print(f"{workload:<52} {impl:<42} {seconds:>9.3f}")
    return {
        "gs_fwdbwd_s": round(gs["ours_s"], 4),
        "gs_fwdbwd_cpu_s": round(gs["ours_cpu_s"], 4),
        "gs_previous_s": round(gs["previous_s"], 4),
        "gs_previous_cpu_s": round(gs["previous_cpu_s"], 4),
        "gs_baseline_s": round(gs_base_s, 4),
        "gs_speedup": round(gs_base_s / gs["ours_s"], 2),
        "mesh_fwdbwd_s": round(mesh["ours_s"], 4),
        "mesh_fwdbwd_cpu_s": round(mesh["ours_cpu_s"], 4),
        "mesh_previous_s": round(mesh["previous_s"], 4),
        "mesh_previous_cpu_s": round(mesh["previous_cpu_s"], 4),
        "mesh_baseline_s": round(mesh_base_s, 4),
        "mesh_speedup": round(mesh_base_s / mesh["ours_s"], 2),
        "mesh_baseline": mesh_baseline,
        "mesh_torch_baseline_s": round(mesh_torch_s, 4),
        "mesh_faces": int(len(faces)),
    }


if __name__ == "__main__":
    main()
