"""The fine stage stops when it stops helping: its mesh judged on the held-out views every few steps.

The fine stage's shading and normal losses fit whatever the guidance's views show, and what they show can lead away
from the garment: on the real chain's pleated skirt (embedded teacher, draft, seed 0) the held-out error rose from
the fine stage's first checkpoint on (10.92 at the start, 11.73 after 25 steps, 13.87 after 200) and so did the
Chamfer to the teacher (2.13 -> 2.24 -> 3.43 mm), so 200 steps bought a mesh the self-check then refused; on the
shirt the best mesh came after 25 steps (error 8.28 -> 7.43, Chamfer 2.10 -> 1.58 mm) and the next 175 lost a
third of that gain (7.82, 1.73 mm). The checks use the self-check's own views and rule
(``pipeline.deform.self_check``): the views no step fitted, the ``improves`` order, and the same start: the
figures of what the fine mesh would replace (the coarse mesh, or the template where the coarse mesh did not beat
it). The stage stops after ``patience`` checks in a row that did not improve on the best so far and hands on the
best checkpoint's mesh, or its own input unchanged where none beat that start.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pipeline.deform.frame import UnitFrame
from pipeline.deform.guidance import Guidance
from pipeline.deform.self_check import improves, view_agreement
from pipeline.geometry.intersections import self_intersection_count


@dataclass
class HeldOutCheckpoints:
    """Held-out figures of a mesh's successive states; the best state so far and whether to stop.

    ``views`` the held-out views (the self-check's judge), ``faces`` the mesh's fixed connectivity ``[F, 3]``,
    ``reference`` the held-out figures (``view_agreement``) a state must improve on to count; ``best_step`` stays 0
    (the input) until one does. ``as_output`` maps a state's unit-frame positions to what the stage would write of
    them (its Taubin smoothing), so each state is judged as it would be handed on: on the capture test's skirt the
    smoothing took the held-out normal error 12.9 -> 11.9 deg, the difference between refused and handed on.
    """

    views: Guidance
    frame: UnitFrame
    faces: np.ndarray
    patience: int
    reference: dict[str, float]
    as_output: Callable[[np.ndarray], np.ndarray] = lambda verts_unit: verts_unit
    best_verts_unit: np.ndarray | None = None
    best_step: int = 0
    misses: int = 0
    log: list[dict[str, Any]] = field(default_factory=list)
    best_figures: dict[str, float] = field(init=False)

    def __post_init__(self) -> None:
        self.best_figures = dict(self.reference)

    def observe(self, step: int, verts_unit: np.ndarray) -> bool:
        """Judge the mesh at ``verts_unit`` ``[V, 3]`` after ``step`` steps; True when the stage should stop."""
        world = self.frame.to_world(self.as_output(verts_unit))
        figures = view_agreement(world, self.faces, self.views)
        # a tangled state is never the best (self_check.improves): the fine stage's steps pushed the cargo
        # trousers' back pockets through the seat within 25 steps (92 face pairs), where the coarse mesh had none
        pairs = self_intersection_count(world, self.faces)
        figures.update(self_intersections=pairs, crosses=pairs > 0)
        self.log.append({"step": step, **figures})
        if improves(figures, self.best_figures):
            self.best_verts_unit, self.best_figures, self.best_step, self.misses = verts_unit.copy(), figures, step, 0
            return False
        self.misses += 1
        return self.misses >= self.patience

    def report(self, steps_run: int) -> dict[str, Any]:
        """What ``metrics.json`` keeps: the steps run, the step handed on (0: the input) and every check's figures."""
        return {"steps_run": steps_run, "best_step": self.best_step, "reference": self.reference, "checks": self.log}
