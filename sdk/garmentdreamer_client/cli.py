"""``garmentdreamer-client``: submit (and follow) jobs; read, list, cancel, delete and download them."""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import asdict
from pathlib import Path
from typing import TextIO

import httpx

from garmentdreamer_client.client import DEFAULT_URL, Client
from garmentdreamer_client.errors import ApiError
from garmentdreamer_client.models import Event

BAR_CELLS = 30


class ProgressBar:
    """``[#########.........]  42% template`` redrawn in place on a terminal, one line per change otherwise; while the
    next stage is queued behind other work: ``[###.....]  16% template: waiting (2 ahead, ~40 s)``."""

    def __init__(self, stream: TextIO = sys.stderr) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self.shown = (-1, "")
        self.progress = 0.0

    def __call__(self, event: Event) -> None:
        if event.progress is not None:
            self.progress = event.progress
        elif event.waiting is None:
            return
        waiting = event.waiting
        label = waiting.describe() if waiting is not None else str(event.data.get("stage") or "")
        percent = int(self.progress * 100)
        if (percent, label) == self.shown:
            return
        self.shown = (percent, label)
        filled = int(self.progress * BAR_CELLS)
        line = f"[{'#' * filled}{'.' * (BAR_CELLS - filled)}] {percent:3d}% {label}"
        if self.tty:
            self.stream.write("\r" + line.ljust(BAR_CELLS + 50))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="garmentdreamer-client", description="Client of the GarmentDreamer service")
    parser.add_argument("--url", default=os.environ.get("GARMENTDREAMER_URL", DEFAULT_URL))
    parser.add_argument("--api-key", default=os.environ.get("GARMENTDREAMER_API_KEY"))
    sub = parser.add_subparsers(dest="command", required=True)
    submit = sub.add_parser("submit", help="queue a job")
    submit.add_argument("prompt")
    submit.add_argument("--seed", type=int)
    submit.add_argument("--preset")
    submit.add_argument("--until")
    submit.add_argument("--capture", metavar="FILE",
                        help="guide the garment by your own 3D Gaussian splat of it (a 3DGS .ply or .spz)")
    submit.add_argument("--wait", action="store_true", help="follow it to the end with a progress bar")
    submit.add_argument("--out", help="with --wait: download the artifacts into this folder")
    for name in ("get", "cancel", "delete"):
        sub.add_parser(name).add_argument("job_id")
    listing = sub.add_parser("list")
    listing.add_argument("--state")
    listing.add_argument("--limit", type=int, default=20)
    download = sub.add_parser("download")
    download.add_argument("job_id")
    download.add_argument("--out", required=True)
    download.add_argument("--name", help="one artifact (default: all)")
    return parser


def _print_job(job) -> None:
    print(json.dumps(asdict(job), indent=2))


def _submit(client: Client, args: argparse.Namespace) -> int:
    if args.capture is not None and not Path(args.capture).is_file():
        print(f"garmentdreamer-client: error: capture: no such file {args.capture!r}", file=sys.stderr)
        return 2
    job = client.submit(args.prompt, seed=args.seed, preset=args.preset, until=args.until, capture=args.capture)
    print(f"job {job.id} {job.state}", file=sys.stderr)
    if not args.wait:
        print(job.id)
        return 0
    bar = ProgressBar()
    job = client.wait(job.id, on_progress=bar)
    bar.close()
    if job.state != "succeeded":
        message = f"{job.error.code}: {job.error.message}" if job.error else job.state
        print(f"job {job.id} {job.state}: {message}", file=sys.stderr)
        return 1
    if args.out:
        for path in client.download_all(job.id, args.out):
            print(path)
    else:
        print(job.id)
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        with Client(args.url, api_key=args.api_key) as client:
            if args.command == "submit":
                return _submit(client, args)
            if args.command == "get":
                _print_job(client.get(args.job_id))
            elif args.command == "cancel":
                _print_job(client.cancel(args.job_id))
            elif args.command == "delete":
                client.delete(args.job_id)
                print(f"job {args.job_id} deleted", file=sys.stderr)
            elif args.command == "list":
                for job in client.list(state=args.state, limit=args.limit).items:
                    print(f"{job.id}  {job.state:9s} {job.progress:4.0%}  {job.prompt}")
            elif args.command == "download":
                if args.name:
                    print(client.download(args.job_id, args.name, args.out))
                else:
                    for path in client.download_all(args.job_id, args.out):
                        print(path)
        return 0
    except ApiError as exc:
        print(f"garmentdreamer-client: error: {exc}", file=sys.stderr)
        return 2
    except httpx.TransportError as exc:
        print(f"garmentdreamer-client: error: cannot reach {args.url} ({exc})", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
