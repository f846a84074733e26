"""``python -m bench.render``: the differentiable renderers, forward + backward, against same-run baselines.

Workloads (issue 3):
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

SIZE_PX = 256
N_GAUSSIANS = 20_000
MESH_VIEWS = 8
REPEATS = 7
BASELINE_REPEATS = 2


CPU_SECONDS: dict[str, float] = {}
"""Median process CPU seconds per step, by workload: steadier than wall time on a machine others load."""


def _median_seconds(step, repeats: int, warmup: int = 1, name: str | None = None) -> float:
    for _ in range(warmup):
        step()
    times, cpu_times = [], []
    for _ in range(repeats):
        started, cpu_started = time.perf_counter(), time.process_time()
        step()
        times.append(time.perf_counter() - started)
        cpu_times.append(time.process_time() - cpu_started)
    if name is not None:
        CPU_SECONDS[name] = statistics.median(cpu_times)
    return statistics.median(times)


def gaussian_scene(seed: int = 0):
    """20k Gaussians on an ellipsoidal shell (a garment's size, metres) and one camera."""
    rng = np.random.default_rng(seed)
    dirs = rng.normal(size=(N_GAUSSIANS, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    means = dirs * np.array([0.35, 0.5, 0.25]) * rng.uniform(0.95, 1.05, (N_GAUSSIANS, 1))
    params = [
        torch.tensor(means, dtype=torch.float32),
        torch.tensor(rng.normal(size=(N_GAUSSIANS, 4)), dtype=torch.float32),
        torch.tensor(rng.uniform(0.004, 0.02, (N_GAUSSIANS, 3)), dtype=torch.float32),
        torch.tensor(rng.uniform(0.3, 0.95, N_GAUSSIANS), dtype=torch.float32),
        torch.tensor(rng.uniform(0, 1, (N_GAUSSIANS, 3)), dtype=torch.float32),
    ]
    cameras = orbit_cameras(15.0, 30.0, 2.2, 45.0, SIZE_PX)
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


def mesh_step(verts, faces, cameras, topology, raster_fn) -> None:
    v = verts.clone().requires_grad_(True)
    raster = raster_fn(v, faces, cameras)
    normals = vertex_normals(v, faces)
    shaded = interpolate(torch.cat([v, normals], dim=-1), raster)
    image = torch.cat([shaded, raster.coverage[..., None]], dim=-1)
    out = antialias(image, raster, topology=topology)
    out.square().mean().backward()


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


def main() -> None:
    torch.manual_seed(0)
    params, cameras = gaussian_scene()
    gs_s = _median_seconds(lambda: gaussian_step(render_gaussians, params, cameras), REPEATS, warmup=2, name="gs")
    # The dense reference takes minutes on 2 cores: one run, no warm-up (it has no compile step).
    gs_base_s = _median_seconds(lambda: gaussian_step(render_gaussians_reference, params, cameras), 1, warmup=0)

    verts, faces, mesh_cameras = mesh_scene()
    topology = mesh_topology(faces)

    def numba_raster(v, f, c):
        return rasterize(v, f, cameras=c)

    mesh_s = _median_seconds(lambda: mesh_step(verts, faces, mesh_cameras, topology, numba_raster), REPEATS,
                             warmup=2, name="mesh")
    mesh_torch_s = _median_seconds(
        lambda: mesh_step(verts, faces, mesh_cameras, topology, _tiled_reference_raster), 1, warmup=0)
    mitsuba_step = _mitsuba_mesh_step()
    if mitsuba_step is not None:
        mesh_baseline = "mitsuba3 llvm_ad_rgb direct_projective"
        mesh_base_s = _median_seconds(mitsuba_step, BASELINE_REPEATS)
    else:
        mesh_baseline = "pure-torch tiled z-buffer twin + same interpolate/antialias"
        mesh_base_s = mesh_torch_s

    rows = [
        ("3DGS 20k @256^2 fwd+bwd", "numba tiles", gs_s),
        ("", "pure-torch reference", gs_base_s),
        (f"mesh {len(faces)} faces x {MESH_VIEWS} views @256^2 + AA fwd+bwd", "numba z-buffer", mesh_s),
        ("", mesh_baseline, mesh_base_s),
        ("", "pure-torch z-buffer twin (1 run)", mesh_torch_s),
    ]
    print(f"{'workload':<52} {'implementation':<42} {'median s':>9}")
    for workload, impl, seconds in rows:
        print(f"{workload:<52} {impl:<42} {seconds:>9.3f}")
    print(json.dumps({
        "gs_fwdbwd_s": round(gs_s, 4),
        "gs_baseline_s": round(gs_base_s, 4),
        "gs_speedup": round(gs_base_s / gs_s, 2),
        "mesh_fwdbwd_s": round(mesh_s, 4),
        "mesh_baseline_s": round(mesh_base_s, 4),
        "mesh_speedup": round(mesh_base_s / mesh_s, 2),
        "mesh_baseline": mesh_baseline,
        "mesh_torch_baseline_s": round(mesh_torch_s, 4),
        "mesh_faces": int(len(faces)),
        "gs_fwdbwd_cpu_s": round(CPU_SECONDS["gs"], 4),
        "mesh_fwdbwd_cpu_s": round(CPU_SECONDS["mesh"], 4),
        "load_average_1min": round(os.getloadavg()[0], 1),
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", ""),
        "machine": f"{platform.machine()} {os.cpu_count()} cores",
    }))


if __name__ == "__main__":
    main()
