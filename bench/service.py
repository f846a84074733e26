"""``python -m bench.service``: submit latency and status-read throughput of the API on loopback, while a
worker computes, against a bare FastAPI endpoint served the same way in the same run (the baseline).

Both servers are separate uvicorn processes (one worker each) on 127.0.0.1; the service runs its embedded mode
(SQLite, local store, filesystem broker) with one Celery worker process running real jobs meanwhile.
Bounded: ``--submits`` requests for latency to each server (sequential, httpx, the two servers taking turns request by
request so both are measured in the same seconds), status reads in windows of ``--seconds`` (``wrk`` when
installed, else httpx; ``--client``), two per server: bare / service / service / bare. Last line: one JSON
object.

``--mix``: fair scheduling on the embedded service (one worker slot). Key A submits one ``high`` job, then key B at
once submits three draft jobs (all ``--until`` a stage, default template, to keep it short).
Each of B's drafts' time to finish (from B's submit) is measured three times in the same run, each on a fresh
service: B's drafts alone (fair scheduler), the mix with the fair scheduler, and the mix with the broker's FIFO
order (``GARMENTDREAMER_SCHEDULER=fifo``, the behaviour before) as the baseline.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
from fastapi import FastAPI
from pydantic import BaseModel

REPO = Path(__file__).resolve().parents[1]
PROMPTS = ("a red t-shirt", "a navy blue knee-length skirt", "black leather trousers", "a green hoodie")


class BareBody(BaseModel):
    prompt: str
    seed: int | None = None


def create_bare_app() -> FastAPI:
    """The baseline: FastAPI with one JSON endpoint per verb and no database."""
    app = FastAPI()

    @app.post("/v1/jobs", status_code=202)
    def submit(body: BareBody) -> dict:
        return {"id": "0" * 32, "state": "queued", "prompt": body.prompt}

    @app.get("/v1/jobs/{job_id}")
    def get(job_id: str) -> dict:
        return {"id": job_id, "state": "running", "progress": 0.5}

    return app


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _serve(factory: str, env: dict[str, str]) -> tuple[subprocess.Popen, str]:
    port = _free_port()
    process = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "--factory", factory, "--host", "127.0.0.1", "--port", str(port),
         "--log-level", "warning", "--no-access-log"],
        cwd=REPO, env={**os.environ, **env}, start_new_session=True,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            httpx.get(url + "/v1/jobs/x", timeout=1)
            return process, url
        except httpx.TransportError:
            time.sleep(0.1)
    raise RuntimeError(f"{factory} did not start")


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


def interleaved_submit_latency_ms(urls: list[str], count: int) -> list[list[float]]:
    """``count`` sequential submits to each server, taking turns request by request (each on its own keep-alive
    connection), so every server's latencies come from the same seconds of the machine: the p99 of a few hundred
    requests is the machine's worst moments, and a baseline measured in other minutes meets other moments."""
    times: list[list[float]] = [[] for _ in urls]
    clients = [httpx.Client(base_url=url, timeout=30) for url in urls]
    try:
        for i in range(count):
            for client, out in zip(clients, times):
                started = time.perf_counter()
                response = client.post("/v1/jobs", json={"prompt": PROMPTS[i % len(PROMPTS)], "seed": i})
                out.append((time.perf_counter() - started) * 1000)
                if response.status_code != 202:
                    raise RuntimeError(f"submit answered {response.status_code}: {response.text[:300]}")
    finally:
        for client in clients:
            client.close()
    return times


def submit_latency_ms(url: str, count: int) -> list[float]:
    times = []
    with httpx.Client(base_url=url, timeout=30) as client:
        for i in range(count):
            started = time.perf_counter()
            response = client.post("/v1/jobs", json={"prompt": PROMPTS[i % len(PROMPTS)], "seed": i})
            times.append((time.perf_counter() - started) * 1000)
            if response.status_code != 202:
                raise RuntimeError(f"submit answered {response.status_code}: {response.text[:300]}")
    return times


async def _reader(client: httpx.AsyncClient, path: str, stop_at: float) -> int:
    done = 0
    while time.perf_counter() < stop_at:
        response = await client.get(path)
        if response.status_code != 200:
            raise RuntimeError(f"status read answered {response.status_code}")
        done += 1
    return done


def read_throughput(url: str, path: str, seconds: float, concurrency: int, client: str = "httpx") -> float:
    """Status reads per second from ``concurrency`` keep-alive connections for ``seconds``; ``client`` "wrk" (a C
    load generator) or "httpx" (asyncio in this process: its own ceiling was about 230 reads/s here)."""
    if client == "wrk":
        return wrk_throughput(url + path, seconds, concurrency)

    async def run() -> float:
        limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
        async with httpx.AsyncClient(base_url=url, timeout=30, limits=limits) as client:
            started = time.perf_counter()
            counts = await asyncio.gather(*[_reader(client, path, started + seconds) for _ in range(concurrency)])
            return sum(counts) / (time.perf_counter() - started)

    return asyncio.run(run())


def balanced_read_throughput(servers: list[tuple[subprocess.Popen, str]], path: str, seconds: float,
                             concurrency: int, client: str) -> list[tuple[float, _CpuSpent, float]]:
    """Each server's reads per second, the CPU its process spent on them and how many there were, over two windows
    of ``seconds`` in the order A B B A: the machine's load drifts over the seconds a run takes, and with one
    window each, one server met a busier minute (a service/bare ratio of 0.74 in one run of six, 0.89-1.11 in the
    rest)."""
    order = [*range(len(servers)), *reversed(range(len(servers)))]
    requests = [0.0] * len(servers)
    spent = [_CpuSpent() for _ in servers]
    for index in order:
        process, url = servers[index]
        with _cpu_spent(process) as window:
            requests[index] += read_throughput(url, path, seconds, concurrency, client) * seconds
        if window.seconds is not None:  # None off Linux, for every window alike
            spent[index].seconds = (spent[index].seconds or 0.0) + window.seconds
    return [(total / (2 * seconds), cpu, total) for total, cpu in zip(requests, spent)]


WRK_THREADS = 1
"""One wrk thread: on 2 cores a second one only competes with the server it measures for the CPU."""


def wrk_throughput(url: str, seconds: float, concurrency: int) -> float:
    """Requests per second that ``wrk`` reached; fails on any answer that is not a 2xx."""
    result = subprocess.run(["wrk", f"-t{min(WRK_THREADS, concurrency)}", f"-c{concurrency}", f"-d{seconds:g}s", url],
                            capture_output=True, text=True, check=True, timeout=seconds + 60)
    if "Non-2xx" in result.stdout or "Socket errors" in result.stdout:
        raise RuntimeError(f"wrk saw failed reads:\n{result.stdout}")
    rate = re.search(r"Requests/sec:\s+([0-9.]+)", result.stdout)
    if rate is None:
        raise RuntimeError(f"wrk printed no rate:\n{result.stdout}{result.stderr}")
    return float(rate.group(1))


def read_client(choice: str) -> str:
    """``auto``: wrk where it is installed (Debian's ``wrk`` package), else the httpx client."""
    if choice == "auto":
        return "wrk" if shutil.which("wrk") else "httpx"
    if choice == "wrk" and not shutil.which("wrk"):
        raise SystemExit("--client wrk: wrk is not installed (apt-get install wrk)")
    return choice


def _stop(process: subprocess.Popen) -> None:
    import signal

    try:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(15)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    except ProcessLookupError:
        pass


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--submits", type=int, default=200)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--concurrency", type=int, default=8)
    parser.add_argument("--client", choices=("auto", "wrk", "httpx"), default="auto",
                        help="status reads' load generator (auto: wrk if installed, else httpx)")
    parser.add_argument("--mix", action="store_true", help="fair scheduling: one high job of key A, drafts of B")
    parser.add_argument("--drafts", type=int, default=3)
    parser.add_argument("--until", default="template", help="--mix: last stage of every job (exports follow)")
    args = parser.parse_args(argv)
    if args.mix:
        mix(args.drafts, args.until)
        return

    data_dir = Path(tempfile.mkdtemp(prefix="bench-service-"))
    env = {"GARMENTDREAMER_DATA_DIR": str(data_dir), "GARMENTDREAMER_MAX_ACTIVE_JOBS_PER_KEY": "100000",
           "GARMENTDREAMER_RATE_LIMIT_PER_MINUTE": "100000000"}
    subprocess.run([sys.executable, "-m", "worker.migrate"], cwd=REPO, env={**os.environ, **env}, check=True,
                   capture_output=True)
    worker = subprocess.Popen(
        [sys.executable, "-m", "celery", "-A", "worker.celery_app:app", "worker", "-Q", "cpu,gpu", "-c", "1",
         "-n", "bench@%h", "--without-gossip", "--without-mingle", "-l", "WARNING"],
        cwd=REPO, env={**os.environ, **env}, start_new_session=True,
    )
    api, api_url = _serve("api.main:create_app", env)
    bare, bare_url = _serve("bench.service:create_bare_app", {})
    try:
        with httpx.Client(base_url=api_url) as client:
            warm = client.post("/v1/jobs", json={"prompt": "a red t-shirt"}).json()["id"]
        with _cpu_spent(bare) as bare_submit_cpu, _cpu_spent(api) as api_submit_cpu:
            api_submit, bare_submit = interleaved_submit_latency_ms([api_url, bare_url], args.submits)
        with httpx.Client(base_url=api_url) as client:
            running = client.get(f"/v1/jobs/{warm}").json()
            finished_before = _finished_stages(client, api_url)
        reads_by = read_client(args.client)
        bare_read, api_read = balanced_read_throughput([(bare, bare_url), (api, api_url)], f"/v1/jobs/{warm}",
                                                       args.seconds, args.concurrency, reads_by)
        (bare_reads, bare_read_cpu, bare_read_count), (api_reads, api_read_cpu, api_read_count) = bare_read, api_read
        with httpx.Client(base_url=api_url) as client:
            stages_during = _finished_stages(client, api_url) - finished_before
    finally:
        for process in (api, bare, worker):
            _stop(process)

    figures = {
        "submit_p50_ms": round(_percentile(api_submit, 0.50), 2),
        "submit_p99_ms": round(_percentile(api_submit, 0.99), 2),
        "bare_post_p50_ms": round(_percentile(bare_submit, 0.50), 2),
        "bare_post_p99_ms": round(_percentile(bare_submit, 0.99), 2),
        "submit_p50_ratio": round(_percentile(api_submit, 0.5) / _percentile(bare_submit, 0.5), 2),
        # issue 17's aim: <= 3
        "submit_p99_ratio": round(_percentile(api_submit, 0.99) / _percentile(bare_submit, 0.99), 2),
        "status_reads_per_s": round(api_reads, 1),
        "bare_reads_per_s": round(bare_reads, 1),
        "status_read_ratio": round(api_reads / bare_reads, 3),
        # the server process's CPU per request: what the load on the machine changes least (None off Linux)
        "submit_cpu_ms": _per_request_ms(api_submit_cpu, args.submits),
        "bare_post_cpu_ms": _per_request_ms(bare_submit_cpu, args.submits),
        "status_read_cpu_ms": _per_request_ms(api_read_cpu, api_read_count),
        "bare_read_cpu_ms": _per_request_ms(bare_read_cpu, bare_read_count),
        "read_windows": "bare, service, service, bare; --seconds each",
        "stages_finished_during_reads": stages_during,
        "first_job_state_at_reads": running["state"],
        "submits": args.submits,
        "seconds": args.seconds,
        "concurrency": args.concurrency,
        "read_client": reads_by,
        "submit_client": "httpx, interleaved with the bare app's",
        "http_parser": _http_parser(),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }
    print(f"{'figure':32s} {'service':>10s} {'bare FastAPI':>13s}")
    print(f"{'submit latency p50 (ms)':32s} {figures['submit_p50_ms']:10.2f} {figures['bare_post_p50_ms']:13.2f}")
    print(f"{'submit latency p99 (ms)':32s} {figures['submit_p99_ms']:10.2f} {figures['bare_post_p99_ms']:13.2f}")
    print(f"{'status reads / s':32s} {figures['status_reads_per_s']:10.1f} {figures['bare_reads_per_s']:13.1f}"
          f"  ({reads_by})")
    if figures["submit_cpu_ms"] is not None:
        print(f"{'server CPU per submit (ms)':32s} {figures['submit_cpu_ms']:10.2f} "
              f"{figures['bare_post_cpu_ms']:13.2f}")
        print(f"{'server CPU per status read (ms)':32s} {figures['status_read_cpu_ms']:10.3f} "
              f"{figures['bare_read_cpu_ms']:13.3f}")
    print(f"submits: sequential httpx, one connection per server, the two servers taking turns; HTTP parser: {figures['http_parser']}; load average at the "
          f"end: {figures['load_average']}")
    print(f"stage runs the worker finished during the read windows: {stages_during}")
    print(json.dumps(figures))


MIX_KEYS = ("key-a", "key-b")
MIX_TIMEOUT_S = 900


def _start_service(scheduler: str) -> tuple[list[subprocess.Popen], str]:
    """A fresh embedded service (own data folder): one worker process with one slot, one API process."""
    data_dir = Path(tempfile.mkdtemp(prefix="bench-mix-"))
    env = {"GARMENTDREAMER_DATA_DIR": str(data_dir), "GARMENTDREAMER_SCHEDULER": scheduler,
           "GARMENTDREAMER_API_KEYS": ",".join(MIX_KEYS), "GARMENTDREAMER_RATE_LIMIT_PER_MINUTE": "100000000"}
    subprocess.run([sys.executable, "-m", "worker.migrate"], cwd=REPO, env={**os.environ, **env}, check=True,
                   capture_output=True)
    worker = subprocess.Popen(
        [sys.executable, "-m", "celery", "-A", "worker.celery_app:app", "worker", "-Q", "cpu,gpu", "-c", "1",
         "-n", f"mix-{scheduler}@%h", "--without-gossip", "--without-mingle", "-l", "WARNING"],
        cwd=REPO, env={**os.environ, **env}, start_new_session=True,
    )
    api, url = _serve("api.main:create_app", env)
    return [api, worker], url


def _client(url: str, key: str) -> httpx.Client:
    return httpx.Client(base_url=url, headers={"Authorization": f"Bearer {key}"}, timeout=30)


def _submit(client: httpx.Client, prompt: str, seed: int, preset: str, until: str) -> str:
    response = client.post("/v1/jobs", json={"prompt": prompt, "seed": seed, "preset": preset,
                                             "options": {"until": until}})
    if response.status_code != 202:
        raise RuntimeError(f"submit answered {response.status_code}: {response.text[:300]}")
    return response.json()["id"]


def _wait_all(client: httpx.Client, ids: list[str], since: float) -> dict[str, float]:
    """Seconds from ``since`` until each job ended (polled every 0.2 s); fails on a job that did not succeed."""
    ended: dict[str, float] = {}
    deadline = time.monotonic() + MIX_TIMEOUT_S
    while len(ended) < len(ids):
        if time.monotonic() > deadline:
            raise RuntimeError(f"jobs did not end within {MIX_TIMEOUT_S} s")
        for job_id in ids:
            if job_id in ended:
                continue
            body = client.get(f"/v1/jobs/{job_id}").json()
            if body["state"] in ("succeeded", "failed", "canceled"):
                if body["state"] != "succeeded":
                    raise RuntimeError(f"job {job_id} {body['state']}: {body.get('error')}")
                ended[job_id] = time.monotonic() - since
        time.sleep(0.2)
    return ended


def _mix_phase(scheduler: str, drafts: int, until: str, with_high: bool) -> dict:
    """One service, one scenario: B's drafts (times from B's submit) and, with_high, A's high job first."""
    processes, url = _start_service(scheduler)
    try:
        with _client(url, MIX_KEYS[0]) as a, _client(url, MIX_KEYS[1]) as b:
            warm = _submit(a, "a plain white t-shirt", 99, "draft", until)  # the worker child's imports, kernels
            _wait_all(a, [warm], time.monotonic())
            high = None
            if with_high:
                high = _submit(a, "a long red evening gown", 1, "high", until)  # B's drafts follow at once
            since = time.monotonic()
            ids = [_submit(b, PROMPTS[i % len(PROMPTS)], i, "draft", until) for i in range(drafts)]
            ended = _wait_all(b, ids, since)
            result = {"draft_s": [round(ended[i], 2) for i in ids],
                      "finish_order": sorted(range(drafts), key=lambda k: ended[ids[k]])}
            if high is not None:
                _wait_all(a, [high], since)
                stages = a.get(f"/v1/jobs/{high}").json()["stages"]
                result["high_stage_s"] = {s["name"]: round(s["seconds"] or 0.0, 2) for s in stages}
            return result
    finally:
        for process in processes:
            _stop(process)


def mix(drafts: int, until: str) -> None:
    alone = _mix_phase("fair", drafts, until, with_high=False)
    fair = _mix_phase("fair", drafts, until, with_high=True)
    fifo = _mix_phase("fifo", drafts, until, with_high=True)
    longest_high_stage = max(max(fair["high_stage_s"].values()), max(fifo["high_stage_s"].values()))
    bound = [round(t + longest_high_stage, 2) for t in alone["draft_s"]]
    print(f"B's drafts (until {until}), seconds from B's submit to the end; one worker slot, embedded service")
    print(f"{'draft':>6s} {'alone':>8s} {'fair mix':>9s} {'FIFO mix':>9s} {'alone + one A stage':>20s}")
    for i in range(drafts):
        print(f"{i + 1:6d} {alone['draft_s'][i]:8.2f} {fair['draft_s'][i]:9.2f} {fifo['draft_s'][i]:9.2f} "
              f"{bound[i]:20.2f}")
    print(f"A's high job, stage seconds: fair {fair['high_stage_s']}  FIFO {fifo['high_stage_s']}")
    print(f"B's finish order: fair {fair['finish_order']}  FIFO {fifo['finish_order']}")
    figures = {
        "until": until, "drafts": drafts,
        "alone_s": alone["draft_s"], "fair_mix_s": fair["draft_s"], "fifo_mix_s": fifo["draft_s"],
        "bound_s": bound, "longest_high_stage_s": longest_high_stage,
        "fair_within_bound": all(t <= b for t, b in zip(fair["draft_s"], bound)),
        "fifo_within_bound": all(t <= b for t, b in zip(fifo["draft_s"], bound)),
        "fair_submit_order": fair["finish_order"] == sorted(fair["finish_order"]),
        "fifo_finish_order": fifo["finish_order"],
        "high_stage_s_fair": fair["high_stage_s"], "high_stage_s_fifo": fifo["high_stage_s"],
    }
    print(json.dumps(figures))


class _CpuSpent:
    seconds: float | None = None


@contextlib.contextmanager
def _cpu_spent(process: subprocess.Popen):
    """CPU seconds (user + system) ``process`` spends in the block, from /proc (None where there is none)."""
    spent = _CpuSpent()
    before = _cpu_s(process.pid)
    yield spent
    after = _cpu_s(process.pid)
    if before is not None and after is not None:
        spent.seconds = after - before


def _cpu_s(pid: int) -> float | None:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime (fields 14, 15)


def _per_request_ms(spent: _CpuSpent, requests: float) -> float | None:
    return None if spent.seconds is None or requests <= 0 else round(spent.seconds * 1000 / requests, 3)


def _http_parser() -> str:
    """What uvicorn's ``--http auto`` picks in both servers: httptools when it imports, else h11."""
    try:
        import httptools  # noqa: F401
    except ImportError:
        return "h11"
    return "httptools"


def _finished_stages(client: httpx.Client, url: str) -> int:
    text = client.get(f"{url}/metrics").text
    total = 0
    for line in text.splitlines():
        if line.startswith("garmentdreamer_stage_duration_seconds_count"):
            total += int(float(line.rsplit(" ", 1)[1]))
    return total


if __name__ == "__main__":
    main()
