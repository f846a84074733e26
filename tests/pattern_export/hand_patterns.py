"""Small patterns built by hand for the export tests, with their true geometry worked out here (not by the code
under test): a two-panel skirt of rectangles with a knife pleat, and a bodice with a quadratic neckline and a cubic
side seam."""

from __future__ import annotations

import numpy as np
import svgpathtools as svgpath
from numpy.polynomial import Polynomial

from pipeline.pattern.model import EdgeRef, Fold, PanelEdge, Pattern, PatternPanel, PatternStitch, Placement

SKIRT_W_M, SKIRT_H_M = 0.6, 0.5
BODICE_W_M, BODICE_H_M = 0.4, 0.5
NECK_CONTROL_M = (0.2, 0.4)
"""The neckline (top edge, from (0.4, 0.5) to (0, 0.5)) dips to this control point: a quadratic Bezier."""
SIDE_CONTROLS_M = ((0.46, 0.15), (0.46, 0.35))
"""The right side seam (from (0.4, 0) to (0.4, 0.5)) bulges out: a cubic Bezier."""
FOLD = Fold(0.1, 0.15, "knife")


def rectangle(name: str, w_m: float, h_m: float, labels: tuple[str, str, str, str],
              folds: tuple[Fold, ...] = ()) -> PatternPanel:
    corners = np.array([[0.0, 0.0], [w_m, 0.0], [w_m, h_m], [0.0, h_m]])
    edges = tuple(PanelEdge(i, (i + 1) % 4, label=labels[i]) for i in range(4))
    return PatternPanel(name, corners, edges, Placement("torso"), folds)


def skirt() -> Pattern:
    """front and back, 0.6 x 0.5 m: bottom edge ``hem``, top edge ``waist``, sides sewn (front's right to back's
    left and front's left to back's right); the front has a knife pleat."""
    front = rectangle("front", SKIRT_W_M, SKIRT_H_M, ("hem", "", "waist", ""), (FOLD,))
    back = rectangle("back", SKIRT_W_M, SKIRT_H_M, ("hem", "", "waist", ""))
    stitches = (PatternStitch(EdgeRef("front", 1), EdgeRef("back", 3)),
                PatternStitch(EdgeRef("front", 3), EdgeRef("back", 1)))
    return Pattern("skirt", (front, back), stitches, design={"pleats": 1}, measurements={"waist": 0.7})


def bodice_panel(name: str = "bodice") -> PatternPanel:
    corners = np.array([[0.0, 0.0], [BODICE_W_M, 0.0], [BODICE_W_M, BODICE_H_M], [0.0, BODICE_H_M]])
    edges = (PanelEdge(0, 1, label="hem"), PanelEdge(1, 2, SIDE_CONTROLS_M), PanelEdge(2, 3, (NECK_CONTROL_M,),
             label="neck"), PanelEdge(3, 0))
    return PatternPanel(name, corners, edges, Placement("torso"))


def tank() -> Pattern:
    """A bodice (curved neck and side) and a plain back rectangle of the same size, sewn at both sides."""
    back = rectangle("back", BODICE_W_M, BODICE_H_M, ("hem", "", "neck", ""))
    stitches = (PatternStitch(EdgeRef("bodice", 1), EdgeRef("back", 3)),
                PatternStitch(EdgeRef("bodice", 3), EdgeRef("back", 1), reverse=False))
    return Pattern("tank", (bodice_panel(), back), stitches)


def bodice_segments_mm() -> list:
    """The bodice outline as svgpathtools segments (complex mm), straight from the numbers above."""
    c = lambda p: complex(p[0] * 1000, p[1] * 1000)  # noqa: E731
    w, h = BODICE_W_M, BODICE_H_M
    return [svgpath.Line(c((0, 0)), c((w, 0))),
            svgpath.CubicBezier(c((w, 0)), c(SIDE_CONTROLS_M[0]), c(SIDE_CONTROLS_M[1]), c((w, h))),
            svgpath.QuadraticBezier(c((w, h)), c(NECK_CONTROL_M), c((0, h))),
            svgpath.Line(c((0, h)), c((0, 0)))]


def bodice_perimeter_mm() -> float:
    return float(sum(s.length(error=1e-12) for s in bodice_segments_mm()))


def bodice_area_mm2() -> float:
    """Exact area inside the bodice outline: Green's theorem over each segment's polynomial form."""
    total = 0.0
    for seg in bodice_segments_mm():
        coeffs = seg.poly()  # numpy poly1d in t, complex
        x = Polynomial(np.real(coeffs.coeffs[::-1]))
        y = Polynomial(np.imag(coeffs.coeffs[::-1]))
        integrand = (x * y.deriv() - y * x.deriv()).integ()
        total += 0.5 * (integrand(1.0) - integrand(0.0))
    return float(total)


FRONT_W_M, FRONT_H_M = 0.3, 0.6
PLACKET_W_M = 0.032
BUTTON_V_M = (0.55, 0.43, 0.31, 0.19, 0.07)
"""Five buttons on the placket's centre line (U = 16 mm), 6.5 mm in radius and 3 mm thick (the model's defaults)."""
POCKET_CHAIN_M = ((0.05, 0.45), (0.05, 0.30), (0.17, 0.30), (0.17, 0.45))
"""A 12 x 15 cm patch pocket's stitch chain on the front: down its left side, along its bottom, up its right."""


def buttoned_front() -> Pattern:
    """A front with a patch pocket, and a placket carrying five buttons sewn to the front's right side."""
    from pipeline.pattern.library.pockets import patch_pocket
    from pipeline.pattern.model import Button

    front = rectangle("front", FRONT_W_M, FRONT_H_M, ("hem", "", "neck", "front"))
    front, pocket, pocket_stitches = patch_pocket(front, "chest", 0.11, 0.45, 0.12, 0.15)
    placket = rectangle("placket", PLACKET_W_M, FRONT_H_M, ("hem", "edge", "neck", ""))
    placket = type(placket)(placket.name, placket.corners_m, placket.edges, placket.placement,
                            buttons=tuple(Button(PLACKET_W_M / 2, v) for v in BUTTON_V_M))
    stitches = (PatternStitch(EdgeRef("front", 1), EdgeRef("placket", 3)), *pocket_stitches)
    return Pattern("buttoned front", (front, placket, pocket), stitches, design={"buttons": len(BUTTON_V_M)})


def box_pleated() -> Pattern:
    """The skirt() with its front's pleat a box pleat over 30-40 cm."""
    base = skirt()
    front = base.panel("front")
    front = type(front)(front.name, front.corners_m, front.edges, front.placement, (Fold(0.3, 0.4, "box"),))
    return Pattern("box pleated", (front, base.panel("back")), base.stitches)
