"""The stage contract: a stage is a pure function from input files to output files plus metrics.

A stage reads its inputs from and writes its outputs to one working folder, by file name. The command line
runs every stage in the same folder; a worker fills a fresh folder from the artifact store before a stage and
uploads the declared outputs after it, so any worker can run any stage and a job resumes from its last finished
stage. A stage never reads another stage's in-memory state.
"""

from __future__ import annotations

import contextlib
import importlib
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pipeline.errors import InvalidInput, StageCanceled
from pipeline.presets import Preset, get_preset

MAX_SEED = 2**31 - 1


@dataclass(frozen=True)
class JobParams:
    """What the user asked for. Validated on construction so every entry point refuses bad input the same way."""

    prompt: str
    seed: int = 0
    preset: str = "draft"
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.prompt, str):
            raise InvalidInput("prompt: expected text", field="prompt")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed <= MAX_SEED:
            raise InvalidInput(f"seed: expected an integer in [0, {MAX_SEED}], got {self.seed!r}", field="seed")
        get_preset(self.preset)

    def to_dict(self) -> dict[str, Any]:
        return {"prompt": self.prompt, "seed": self.seed, "preset": self.preset, "options": dict(self.options)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "JobParams":
        return cls(
            prompt=data["prompt"],
            seed=data.get("seed", 0),
            preset=data.get("preset", "draft"),
            options=dict(data.get("options") or {}),
        )


ProgressFn = Callable[[float, str], None]
EventFn = Callable[[dict[str, Any]], None]


def _no_cancel() -> bool:
    return False


@dataclass
class StageContext:
    """Everything a stage may touch: its folder, the job's parameters and the progress / cancel channels."""

    workdir: Path
    params: JobParams
    stage_name: str = ""
    on_event: EventFn | None = None
    is_canceled: Callable[[], bool] = _no_cancel

    @property
    def preset(self) -> Preset:
        return get_preset(self.params.preset)

    def path(self, name: str) -> Path:
        return self.workdir / name

    def progress(self, fraction: float, message: str = "") -> None:
        """Report progress within this stage (0..1) and give cancel a chance to stop it."""
        self.check_canceled()
        if self.on_event is not None:
            fraction = min(max(float(fraction), 0.0), 1.0)
            self.on_event({"type": "progress", "stage": self.stage_name, "progress": fraction, "message": message})

    def preview(self, name: str) -> None:
        """Announce that ``name`` (already written in the folder) is a preview a viewer may show now."""
        if self.on_event is not None:
            self.on_event({"type": "preview", "stage": self.stage_name, "artifact": name})

    def check_canceled(self) -> None:
        if self.is_canceled():
            raise StageCanceled(f"job canceled during stage {self.stage_name!r}")


@dataclass(frozen=True)
class StageResult:
    """What a stage made: the files it wrote (names in its folder) and the metrics that land in metrics.json."""

    files: tuple[str, ...]
    metrics: Mapping[str, Any] = field(default_factory=dict)


StageFn = Callable[[StageContext], StageResult]


@dataclass(frozen=True)
class Stage:
    """One pipeline step. ``inputs`` must exist before it runs; ``optional_inputs`` are used when present."""

    name: str
    entry: str
    """``module:function`` of the stage function, imported only when the stage runs (the API never imports torch)."""
    inputs: tuple[str, ...] = ()
    optional_inputs: tuple[str, ...] = ()
    queue: str = "cpu"
    """Which worker queue runs it (``cpu`` or ``gpu``); the worker's routing table reads this."""
    final: bool = False
    """Final stages (export, evaluate) run after whichever stage ``--until`` names."""


def load_stage_fn(stage: Stage) -> StageFn:
    module_name, _, fn_name = stage.entry.partition(":")
    return getattr(importlib.import_module(module_name), fn_name)


@contextlib.contextmanager
def deterministic_torch() -> Iterator[None]:
    """Same seed, same garment: torch's deterministic kernels while a stage runs, the caller's setting after.

    On the CPU the backward of a gather such as ``verts[faces]`` accumulates with parallel atomic adds whose order
    follows thread timing, so two runs of the deformer from the same inputs drifted millimetres apart (and the
    service's files differed from the command line's). The deterministic path measured no slower here.
    ``warn_only``: an op without a deterministic kernel (some CUDA ones) warns instead of failing the job.
    """
    import torch

    was_on = torch.are_deterministic_algorithms_enabled()
    was_warn_only = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.use_deterministic_algorithms(True, warn_only=True)
    try:
        yield
    finally:
        torch.use_deterministic_algorithms(was_on, warn_only=was_warn_only)


def timed_run(stage: Stage, ctx: StageContext) -> tuple[StageResult, float]:
    """Run one stage, returning its result and wall seconds."""
    fn = load_stage_fn(stage)
    started = time.perf_counter()
    with deterministic_torch():
        result = fn(ctx)
    return result, time.perf_counter() - started
