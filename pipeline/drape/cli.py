"""``garmentdreamer drape GARMENT --motion walk --out DIR``: drape a garment made earlier, or brought by the user."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pipeline.drape.motion import MOTIONS


def add_drape_parser(sub) -> None:
    """Register the ``drape`` subcommand on the main parser's subparsers."""
    drape = sub.add_parser("drape", help="put a garment mesh on the body and play a motion (draped.glb, animation.glb)")
    drape.add_argument("garment", type=Path, help="garment mesh (.glb, .obj, .ply), metres, Y up, made for the body")
    drape.add_argument("--motion", choices=MOTIONS, default="walk")
    drape.add_argument("--out", required=True, type=Path, help="folder the files are written to")
    drape.add_argument("--shape", action="append", default=[], metavar="KEY=VALUE",
                       help="body phenotype in [0, 1]: gender, age, muscle, weight, height, proportions (repeatable)")
    drape.add_argument("--pose", type=Path, help="JSON file {bone: [rx, ry, rz] degrees} for --motion pose")
    drape.add_argument("--seconds", type=float, help="motion length (default: the motion's own)")
    drape.add_argument("--fps", type=float, help="animation frames per second (default 24)")
    drape.add_argument("--fabric", help="cloth to simulate: chiffon, silk, satin, knit, cotton, denim, leather, ... "
                       "(default cotton)")
    drape.add_argument("--tightness", type=float, help="rest-shape scale, 0.8..1.2 (< 1 fits tighter)")


def _options(args: argparse.Namespace) -> dict:
    from pipeline.errors import InvalidInput

    options: dict = {"drape": True, "motion": args.motion}
    shape = {}
    for pair in args.shape:
        key, sep, value = pair.partition("=")
        try:
            shape[key] = float(value)
        except ValueError:
            sep = ""
        if not sep or not key:
            raise InvalidInput(f"--shape: expected KEY=NUMBER, got {pair!r}", field="body")
    if shape:
        options["body"] = shape
    if args.pose is not None:
        try:
            options["pose"] = json.loads(args.pose.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise InvalidInput(f"--pose: could not read a JSON object from {args.pose} ({exc})", field="pose") from None
    for key in ("seconds", "fps", "tightness", "fabric"):
        if getattr(args, key) is not None:
            options[key] = getattr(args, key)
    return options


def run_drape_command(args: argparse.Namespace) -> int:
    from pipeline.drape.drape import drape_garment
    from pipeline.drape.stage import drape_metrics, load_garment_file, request_from_options, write_outputs
    from pipeline.runner import merge_metrics

    request, config = request_from_options(_options(args))
    vertices, faces = load_garment_file(args.garment)
    args.out.mkdir(parents=True, exist_ok=True)
    last_tenth = [0]

    def progress(fraction: float, message: str) -> None:
        tenth = int(fraction * 10)
        if tenth > last_tenth[0]:
            last_tenth[0] = tenth
            print(f"drape {tenth * 10:3d}% {message}", file=sys.stderr, flush=True)

    import time

    started = time.perf_counter()
    result = drape_garment(vertices, faces, request, config, progress=progress)
    files = write_outputs(result, args.out)
    merge_metrics(args.out, "drape", drape_metrics(result), time.perf_counter() - started)
    for name in files:
        print(f"{name}: {(args.out / name).resolve()}")
    return 0
