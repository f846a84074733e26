"""Which queue a stage run goes to when it is queued: the differentiable stages go to ``gpu`` while a live worker
serves it, everything else (and those, without a GPU worker) to the stage's own queue in ``pipeline/registry.py``.

Decided when a stage is queued, from the workers' beats (``worker.sweep``), so a deployment without a GPU worker
never strands a stage on a queue nobody reads, and one with a GPU worker gives it the work that needs it: the
Gaussians, the deformer and the texture fit, which are also the stages that load a model plug-in's weights.
"""

from __future__ import annotations

from pipeline.registry import get_stage

GPU_STAGES = frozenset({"splats", "deform", "texture"})


def queue_for(stage: str, served: set[str]) -> str:
    """``gpu`` for a GPU stage while some live worker serves ``gpu``; else the stage's registry queue."""
    if stage in GPU_STAGES and "gpu" in served:
        return "gpu"
    return get_stage(stage).queue
