"""The same job through the product's two doors gives the same files.

A user who runs `garmentdreamer generate` and a user who POSTs the same prompt, seed and preset to `garmentdreamer
serve` must get byte-identical garments: the service only schedules the pipeline (each stage in a fresh folder
filled from the store, in a Celery worker process), it must not change what the pipeline computes.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from garmentdreamer_client import Client
from tests.service.servers import REPO, running_server

PROMPT = "a red denim skirt with pleats"
SEED = 7
JOB_TIMEOUT_S = 600
# Files whose bytes are the garment; metrics.json is compared without its wall-clock figures.
GARMENT_FILES = {"garment.glb", "garment.obj", "garment.mtl", "garment.png", "gaussians.ply", "gaussians.spz",
                 "views.npz", "template.ply", "coarse.ply", "fine.ply", "textured.ply", "texture.png", "spec.json"}


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _without_timings(value: Any) -> Any:
    """metrics.json with every duration left out (they differ run to run; nothing else may)."""
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items() if "seconds" not in k and not k.endswith("_s")}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def _start_generate(out: Path, log: Path) -> subprocess.Popen:
    exe = Path(sys.executable).with_name("garmentdreamer")
    command = [str(exe)] if exe.exists() else [sys.executable, "-m", "pipeline"]
    return subprocess.Popen([*command, "generate", PROMPT, "--seed", str(SEED), "--out", str(out)], cwd=REPO,
                            env=os.environ.copy(), stdout=log.open("w"), stderr=subprocess.STDOUT, text=True)


def _finished(process: subprocess.Popen, log: Path) -> None:
    try:
        process.wait(timeout=JOB_TIMEOUT_S)
    finally:
        process.kill()  # no-op when it ended; a hung one must not outlive the test
    assert process.returncode == 0, log.read_text()[-4000:]


@pytest.mark.slow
def test_service_job_gives_the_files_generate_writes(tmp_path):
    cli_dir, service_dir = tmp_path / "cli", tmp_path / "service"
    # both doors at once (each is mostly one core's work): the bytes may not depend on what else the machine runs
    generate_log = tmp_path / "generate.log"
    generating = _start_generate(cli_dir, generate_log)

    data_dir = tmp_path / "serve-data"
    data_dir.mkdir()
    try:
        with running_server(data_dir) as url, Client(url) as client:
            job = client.submit(PROMPT, seed=SEED, preset="draft")
            finished = client.wait(job.id, timeout_s=JOB_TIMEOUT_S)
            assert finished.state == "succeeded", finished
            # `serve`'s one embedded worker takes both queues: the GPU stages go to its gpu queue, none is re-sent
            queues = {s.name: s.queue for s in finished.stages}
            assert queues["splats"] == queues["deform"] == queues["texture"] == "gpu", queues
            assert queues["parse"] == queues["template"] == queues["export"] == "cpu", queues
            assert all(s.attempts == 1 for s in finished.stages), finished.stages
            downloaded = {path.name for path in client.download_all(job.id, service_dir)}
    finally:
        _finished(generating, generate_log)

    missing = GARMENT_FILES - downloaded
    assert not missing, f"the service job has no {sorted(missing)}"
    compared = sorted(downloaded - {"metrics.json"})
    absent = [name for name in compared if not (cli_dir / name).is_file()]
    assert not absent, f"the service gave {absent} but `generate` did not write them"
    differing = [name for name in compared if _sha256(service_dir / name) != _sha256(cli_dir / name)]
    assert not differing, f"these files differ between the service job and `generate`: {differing}"

    cli_metrics = json.loads((cli_dir / "metrics.json").read_text())
    service_metrics = json.loads((service_dir / "metrics.json").read_text())
    assert _without_timings(service_metrics) == _without_timings(cli_metrics)
