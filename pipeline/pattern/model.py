"""A sewing pattern: flat panels (outlines of straight and Bezier edges, in metres) and the stitches between edges.

Pattern space is the cutting table: U across the fabric (weft), V along the grain (warp), metres. A panel's
outline runs counter-clockwise. An edge that no stitch names is an opening edge and carries the label of the
garment opening it bounds (``hem``, ``neck``, ``arm_l``...); the sewn garment's boundary loops take their labels
from these.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class PanelEdge:
    start: int
    """Index of the corner the edge leaves from (outline order, counter-clockwise)."""
    end: int
    control_m: tuple[tuple[float, float], ...] = ()
    """Absolute pattern-space control points: none = straight, one = quadratic Bezier, two = cubic."""
    label: str = ""
    """The opening this edge bounds when no stitch closes it (empty for stitched edges)."""


@dataclass(frozen=True)
class Fold:
    """A pleat folded into the panel: the fabric between ``u_from_m`` and ``u_to_m`` (pattern U, on every row)
    is laid under its neighbour when the panel is placed, so the sewn garment carries the fold."""

    u_from_m: float
    u_to_m: float
    kind: str = "knife"
    """``knife`` (one fold, all pleats facing one way) or ``box`` (two folds meeting)."""


@dataclass(frozen=True)
class Button:
    """A button on a panel: a disc of ``radius_m`` centred at (``u_m``, ``v_m``) in pattern space, standing
    ``thickness_m`` off the cloth. The mesher puts a ring of vertices on its rim; the sewn garment raises the rim
    and centre by the thickness (pipeline.pattern.closures)."""

    u_m: float
    v_m: float
    radius_m: float = 0.0065
    thickness_m: float = 0.003


@dataclass(frozen=True)
class Placement:
    """How the flat panel is lifted around the body before sewing (see pipeline.pattern.place)."""

    kind: str
    """``torso`` (wrapped on the torso's cylinder), ``limb`` (wrapped around an arm or leg), ``blend``, or one
    laid from the panels it is sewn to (``collar``, ``cuff``, ``hood``: see pipeline.pattern.attach)."""
    params: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SewnOnSite:
    """Where another panel (a pocket, a flap) is sewn onto the inside of this one: a chain of straight stitch lines
    through ``corners_m`` (line k runs from corner k to corner k + 1; ``open_lines`` break it into several chains)
    and the ``region_m`` polygon the sewn-on panel covers.

    Meshing puts a row of vertices along each line; the host's faces inside the region are cut loose along the
    lines (their line vertices duplicated, except the chain's two ends) so the sewn-on panel's edges weld to the
    outside faces' copies. Every seam then joins two sheets, as a 2-manifold needs: the host's fabric under a
    pocket hangs as its own layer from the pocket's open top, and the pocket's mouth is one boundary loop (its
    open edge, then the loose side of the lines)."""

    name: str
    corners_m: np.ndarray
    """[k, 2] the stitch chain's corners in this panel's pattern space (k - 1 lines)."""
    region_m: np.ndarray
    """[m, 2] counter-clockwise polygon of the covered region (its faces are the ones cut loose)."""
    open_lines: tuple[int, ...] = ()
    """Lines of the chain that are not sewn (line k from corner k to k + 1): the chain breaks there into separate
    chains, each cut loose between its own two ends (a pouch pocket's top and bottom seams, its hand openings
    between them)."""

    def line_name(self, k: int) -> str:
        return f"{self.name}:{k}"

    def line_indices(self) -> list[int]:
        """Indices k of the sewn lines (corner k to corner k + 1)."""
        return [k for k in range(len(self.corners_m) - 1) if k not in self.open_lines]

    def lines(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(name, start, end) of every stitch line."""
        c = np.asarray(self.corners_m, dtype=np.float64)
        return [(self.line_name(k), c[k], c[k + 1]) for k in self.line_indices()]

    def chains(self) -> list[list[int]]:
        """The sewn lines' indices, grouped into chains of consecutive lines (one chain unless ``open_lines``)."""
        out: list[list[int]] = []
        for k in self.line_indices():
            if out and out[-1][-1] == k - 1:
                out[-1].append(k)
            else:
                out.append([k])
        return out


@dataclass(frozen=True)
class PatternPanel:
    name: str
    corners_m: np.ndarray
    """[n, 2] outline corners in pattern space (metres), counter-clockwise."""
    edges: tuple[PanelEdge, ...]
    """The closed outline: ``edges[i].end == edges[i + 1].start``."""
    placement: Placement
    folds: tuple[Fold, ...] = ()
    sites: tuple[SewnOnSite, ...] = ()
    """Interior stitch lines where other panels are sewn on (pockets, flaps)."""

    def line(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Start and end of the interior stitch line ``name`` (see SewnOnSite)."""
        for site in self.sites:
            for line_name, a, b in site.lines():
                if line_name == name:
                    return a, b
        raise KeyError(f"panel {self.name!r} has no interior line {name!r}")

    def line_length_m(self, name: str) -> float:
        a, b = self.line(name)
        return float(np.linalg.norm(b - a))

    def ref_length_m(self, ref: "EdgeRef") -> float:
        """Length of the edge or interior line a stitch end names."""
        return self.line_length_m(ref.line) if ref.line else self.edge_length_m(ref.edge)
    buttons: tuple[Button, ...] = ()
    mesh_scale: float = 1.0
    """This panel's mesh edge length over the pattern's (a narrow placket carrying buttons is meshed finer)."""

    def edge_points(self, index: int, samples: int) -> np.ndarray:
        """[samples, 2] points along edge ``index`` from its start corner to its end corner, evenly spaced by
        arc length (both ends included)."""
        dense = self.edge_polyline(index, 64 if self.edges[index].control_m else 2)
        return resample_polyline(dense, samples)

    def edge_polyline(self, index: int, samples: int = 64) -> np.ndarray:
        edge = self.edges[index]
        p0, p1 = self.corners_m[edge.start], self.corners_m[edge.end]
        t = np.linspace(0.0, 1.0, samples)[:, None]
        ctrl = [np.asarray(c, dtype=np.float64) for c in edge.control_m]
        if not ctrl:
            return p0 + t * (p1 - p0)
        if len(ctrl) == 1:
            return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * ctrl[0] + t**2 * p1
        return (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * ctrl[0] + 3 * (1 - t) * t**2 * ctrl[1] + t**3 * p1

    def edge_length_m(self, index: int) -> float:
        line = self.edge_polyline(index, 64 if self.edges[index].control_m else 2)
        return float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum())

    def outline(self, samples_per_curve: int = 32) -> np.ndarray:
        """[m, 2] the closed outline as one polyline (each corner once)."""
        parts = [self.edge_polyline(i, samples_per_curve if e.control_m else 2)[:-1] for i, e in enumerate(self.edges)]
        return np.concatenate(parts)

    def area_m2(self) -> float:
        p = self.outline()
        return float(0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


@dataclass(frozen=True)
class EdgeRef:
    panel: str
    edge: int
    """Outline edge index; -1 when ``line`` names an interior stitch line instead."""
    line: str = ""
    """An interior stitch line of the panel (``SewnOnSite.line_name``): the other end is sewn onto the panel's
    inside, not onto its outline."""
    under: bool = False
    """With ``line``: the line's loose side (the copies of its vertices that the host's faces cut loose under the
    sewn-on panel use), where a sewn-on panel's lining is sewn (a pouch pocket's back, closing the slit)."""


@dataclass(frozen=True)
class PatternStitch:
    """Edge ``a`` is sewn to edge ``b``. With ``reverse`` (the usual case for two counter-clockwise outlines laid
    face to face) a's start meets b's end."""

    a: EdgeRef
    b: EdgeRef
    reverse: bool = True
    gather: float = 1.0
    """``b`` is this many times longer than ``a`` and gathered onto it (a gathered skirt's top onto its band);
    both get the same stitch count, so the cloth takes up the extra length in gathers."""
    ridge_m: float = 0.0
    """How far the sewn seam stands out of the cloth (a zip's teeth); 0 for a plain seam."""


@dataclass(frozen=True)
class Pattern:
    kind: str
    """The garment kind (``t-shirt``, ``pleated skirt``...)."""
    panels: tuple[PatternPanel, ...]
    stitches: tuple[PatternStitch, ...]
    design: dict[str, Any] = field(default_factory=dict)
    """The design parameters the pattern was cut from (JSON-able)."""
    measurements: dict[str, float] = field(default_factory=dict)
    """The body measurements (metres) it was cut for."""

    def panel(self, name: str) -> PatternPanel:
        for p in self.panels:
            if p.name == name:
                return p
        raise KeyError(f"pattern {self.kind!r} has no panel {name!r}")

    def panel_index(self, name: str) -> int:
        return [p.name for p in self.panels].index(name)

    def stitched_edges(self) -> set[tuple[str, int]]:
        return {(r.panel, r.edge) for s in self.stitches for r in (s.a, s.b) if not r.line}

    def opening_edges(self) -> list[tuple[str, int, str]]:
        """(panel, edge, label) of every edge no stitch closes."""
        sewn = self.stitched_edges()
        return [(p.name, i, e.label) for p in self.panels for i, e in enumerate(p.edges) if (p.name, i) not in sewn]


def resample_polyline(points: np.ndarray, samples: int) -> np.ndarray:
    """``samples`` points evenly spaced by arc length along ``points`` (ends kept)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, s[-1], samples)
    return np.stack([np.interp(target, s, points[:, k]) for k in range(points.shape[1])], 1)
