"""Same seed, same garment: a stage's torch work gives the same bits in every process.

The deformer's regularisers gather vertices by face (``verts[faces]``); on the CPU the backward of such a gather
adds into the vertex gradients with parallel atomics, so with two threads the sum's order (and its last bits)
followed thread timing, and runs of the same job drifted apart. Stages run under ``deterministic_torch``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import torch

from pipeline.stage import JobParams, Stage, StageContext, deterministic_torch, timed_run

REPO = Path(__file__).resolve().parents[2]

GRADIENT_DIGEST = textwrap.dedent("""
    import hashlib, sys
    import pipeline, torch
    from pipeline.stage import deterministic_torch
    import trimesh
    from pipeline.deform.regularizers import normal_consistency_loss
    from pipeline.deform.topology import build_topology
    mesh = trimesh.creation.icosphere(subdivisions=5)
    topo = build_topology(mesh.faces, len(mesh.vertices))
    verts = torch.tensor(mesh.vertices, dtype=torch.float32)
    verts = (verts * (1 + 0.05 * torch.sin(7 * verts[:, :1]))).requires_grad_(True)
    with deterministic_torch():
        normal_consistency_loss(verts, topo).backward()
    print(hashlib.sha256(verts.grad.numpy().tobytes()).hexdigest())
""")


def test_gather_gradients_have_the_same_bits_in_every_process():
    # ACTIVE OpenMP threads make the thread timing (and so any order-dependence) vary the most between runs.
    env = {**os.environ, "OMP_WAIT_POLICY": "ACTIVE", "OMP_NUM_THREADS": "2", "PYTHONPATH": str(REPO)}
    digests = set()
    for _ in range(3):
        done = subprocess.run([sys.executable, "-c", GRADIENT_DIGEST], cwd=REPO, env=env, capture_output=True,
                              text=True, timeout=120)
        assert done.returncode == 0, done.stderr[-2000:]
        digests.add(done.stdout.strip().splitlines()[-1])
    assert len(digests) == 1, digests


def test_stages_run_deterministically_and_the_callers_setting_comes_back(tmp_path, monkeypatch):
    (tmp_path / "probe_stage.py").write_text(textwrap.dedent("""
        import torch
        from pipeline.stage import StageResult
        def run(ctx):
            return StageResult(files=(), metrics={"deterministic": torch.are_deterministic_algorithms_enabled()})
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    before = torch.are_deterministic_algorithms_enabled()
    result, _ = timed_run(Stage(name="probe", entry="probe_stage:run"),
                          StageContext(workdir=tmp_path, params=JobParams(prompt="a red t-shirt")))
    assert result.metrics["deterministic"] is True
    assert torch.are_deterministic_algorithms_enabled() == before
    with deterministic_torch():
        assert torch.are_deterministic_algorithms_enabled()
    assert torch.are_deterministic_algorithms_enabled() == before
