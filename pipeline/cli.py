"""``garmentdreamer`` command line: ``generate`` runs the pipeline in-process; ``serve`` starts the embedded service."""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from pathlib import Path
from typing import Any

from pipeline.drape.cli import add_drape_parser, run_drape_command
from pipeline.errors import PipelineError
from pipeline.presets import DEFAULT_PRESET, PRESETS
from pipeline.registry import STOPPABLE_STAGES, plan
from pipeline.stage import JobParams


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="garmentdreamer", description="Text prompt to a wearable 3D garment.")
    sub = parser.add_subparsers(dest="command", required=True)

    gen = sub.add_parser("generate", help="make a garment from a prompt, in this process")
    gen.add_argument("prompt", help='e.g. "a red denim mini skirt with pleats"')
    gen.add_argument("--out", required=True, type=Path, help="folder the files are written to")
    gen.add_argument("--seed", type=int, default=0, help="same seed, same garment (default 0)")
    gen.add_argument("--preset", choices=sorted(PRESETS), default=DEFAULT_PRESET)
    gen.add_argument("--until", choices=STOPPABLE_STAGES, default=None, help="last stage to run (exports follow)")
    gen.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                     help="stage option (repeatable); e.g. guidance=capture capture=scan.ply capture.up=+z")

    add_drape_parser(sub)

    serve = sub.add_parser("serve", help="start the embedded service (API + worker, no external servers)")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    return parser


def _parse_options(pairs: list[str]) -> dict[str, Any]:
    options: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise PipelineError(f"--option: expected KEY=VALUE, got {pair!r}", field="options")
        options[key] = value
    return options


class _StageLines:
    """One line per stage on stderr, with a progress fraction while it runs (cheap, works in CI logs)."""

    def __init__(self, stages: list[str]) -> None:
        self.stages = stages
        self.last_tenth: dict[str, int] = {}

    def __call__(self, event: dict[str, Any]) -> None:
        kind, stage = event["type"], event.get("stage", "")
        index = self.stages.index(stage) + 1 if stage in self.stages else 0
        prefix = f"[{index}/{len(self.stages)}] {stage}"
        if kind == "stage_started":
            print(f"{prefix} ...", file=sys.stderr, flush=True)
        elif kind == "progress":
            tenth = int(event["progress"] * 10)
            if tenth > self.last_tenth.get(stage, 0):
                self.last_tenth[stage] = tenth
                print(f"{prefix} {tenth * 10:3d}% {event.get('message', '')}".rstrip(), file=sys.stderr, flush=True)
        elif kind == "stage_finished":
            print(f"{prefix} done in {event['seconds']:.2f} s", file=sys.stderr, flush=True)


def _stage_capture(options: dict[str, Any], out: Path) -> None:
    """With ``--option capture=FILE``: check the file now (before minutes of template work) and copy it into the
    job's folder as the capture input the Gaussian stage reads; the option then names that copy."""
    from pipeline.guidance.capture.io import CAPTURE_FIELD, CAPTURE_FILES

    source = options.get(CAPTURE_FIELD)
    if source is None and options.get("guidance") != "capture":
        return
    from pipeline.guidance.capture.guide import check_capture, check_capture_choice

    check_capture_choice(options, source is not None)
    path = Path(str(source)).expanduser()
    if not path.is_file():
        raise PipelineError(f"{CAPTURE_FIELD}: no such file {str(source)!r}", field=CAPTURE_FIELD)
    summary = check_capture(path, options)
    out.mkdir(parents=True, exist_ok=True)
    for name in CAPTURE_FILES.values():
        (out / name).unlink(missing_ok=True)
    target = out / CAPTURE_FILES[summary["format"]]
    if path.resolve() != target.resolve():
        shutil.copyfile(path, target)
    options[CAPTURE_FIELD] = target.name
    print(f"capture: {summary['garment_gaussians']} of {summary['gaussians']} Gaussians look like the garment",
          file=sys.stderr)


def _generate(args: argparse.Namespace) -> int:
    from pipeline.runner import run_pipeline

    options = _parse_options(args.option)
    _stage_capture(options, args.out)
    params = JobParams(prompt=args.prompt, seed=args.seed, preset=args.preset, options=options)
    stages = [s.name for s in plan(args.until, params.options, params.preset)]
    run_pipeline(params, args.out, until=args.until, on_event=_StageLines(stages))
    print(f"garment: {(args.out / 'garment.glb').resolve()}")
    return 0


def _serve(args: argparse.Namespace) -> int:
    try:
        from api.embedded import serve  # the service layer sits above the pipeline; imported only for `serve`
    except ImportError as exc:
        raise PipelineError(f"serve: the service is not installed ({exc})") from None
    serve(host=args.host, port=args.port, data_dir=Path(os.environ.get("GARMENTDREAMER_DATA_DIR", "./data")))
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _build_parser().parse_args(argv)
    try:
        if args.command == "generate":
            return _generate(args)
        if args.command == "drape":
            return run_drape_command(args)
        return _serve(args)
    except PipelineError as exc:
        print(f"garmentdreamer: error: {exc.message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("garmentdreamer: interrupted", file=sys.stderr)
        return 130
