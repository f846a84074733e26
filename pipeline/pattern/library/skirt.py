"""Skirts: a waistband and a front and a back panel; straight (pencil), A-line, or pleated with knife or box
pleats folded into the panels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, bezier_split, panel, stitch
from pipeline.pattern.model import Fold, Pattern, PatternPanel, PatternStitch, Placement

WAISTBAND_HEIGHT_M = 0.035


@dataclass(frozen=True)
class SkirtCut:
    """A skirt's numbers on a body (metres; V = height above the floor)."""

    waist_y_m: float
    hip_y_m: float
    hem_y_m: float
    waist_girth_m: float
    """Garment girth at the waistband (body waist + ease)."""
    hip_girth_m: float
    hem_girth_m: float
    pleats: int = 0
    """Pleats per panel (front and back each)."""
    pleat_intake_m: float = 0.0
    """Fabric folded under per pleat."""
    pleat_kind: str = "knife"


def band_panel(name: str, half_girth_m: float, top_y_m: float, arc: tuple[float, float], ring: str,
               cuts_u_m: list[float] = (), opening: str = "waist") -> PatternPanel:
    """The front or back half of a waistband, centred on U = 0; its lower edge is split at ``cuts_u_m`` (where
    the skirt's pleats are tucked) into ``join_<k>`` stretches, k from the right."""
    lo, w = top_y_m - WAISTBAND_HEIGHT_M, 0.5 * half_girth_m
    bottom = [(-w, lo)] + [(u, lo) for u in sorted(cuts_u_m)] + [(w, lo)]
    n_join = len(bottom) - 1
    labels = [f"join_{n_join - 1 - k}" for k in range(n_join)] + ["side_l", opening, "side_r"]
    return panel(name, bottom + [(w, top_y_m), (-w, top_y_m)], labels, Placement("torso", {"arc": arc, "ring": ring}))


MAX_SIDE_LEAN_DEG = 60.0
"""A side seam leaning more than this from the hip corner (a short skirt flared a lot: a cone from the waist, not
from the hip) keeps a straight hem."""


@dataclass(frozen=True)
class CurvedHem:
    """A flared panel's hem as a pattern maker draws it: raised at each side so the side seam from the hip corner
    is as long as the centre line from the hip row to the hem, squared off the side seam there and flat at the
    centre. Both hang straight down from the hip, so the hem hangs level. A straight hem across leaves the side
    seam longer (by 33 mm on a dress whose side seam leans 25 deg) and the cloth hangs the sides down by about as
    much (29 mm, sewn); a hem drawn round the lines' meeting point, as for a cone, raises the sides by 3x that
    (they hung 38 mm high, sewn: the skirt hangs from the hips, it is not a cone)."""

    corner_r: tuple[float, float]
    """The +U corner; the -U corner is its mirror."""
    control_r: tuple[float, float]
    """The cubic's control next to the +U corner; the other is its mirror."""

    def _bezier(self) -> tuple[tuple[float, float], tuple[tuple[float, float], ...], tuple[float, float]]:
        (u, v), (cu, cv) = self.corner_r, self.control_r
        return (-u, v), ((-cu, cv), (cu, cv)), (u, v)

    def point(self, fraction: float) -> tuple[float, float]:
        """The hem at ``fraction`` of its curve parameter (-1 the -U corner, 0 the centre, 1 the +U corner)."""
        p0, controls, p1 = self._bezier()
        _, at, _ = bezier_split(p0, controls, p1, 0.5 * (fraction + 1.0))
        return float(at[0]), float(at[1])

    def controls(self, fraction_from: float, fraction_to: float) -> tuple[tuple[float, float], ...]:
        """Cubic controls of the hem between two fractions, running towards +U (counter-clockwise)."""
        t0, t1 = 0.5 * (fraction_from + 1.0), 0.5 * (fraction_to + 1.0)
        p0, controls, p1 = self._bezier()
        head, at_t1, _ = bezier_split(p0, controls, p1, t1) if t1 < 1.0 else (controls, p1, ())
        if t0 > 0.0:
            _, _, head = bezier_split(p0, head, at_t1, t0 / t1)
        return tuple((float(u), float(v)) for u, v in head)


@dataclass(frozen=True)
class StraightHem:
    """The hem of a panel whose side seams do not flare: straight across, level as it is."""

    half_width_m: float
    hem_v_m: float

    def point(self, fraction: float) -> tuple[float, float]:
        return float(fraction * self.half_width_m), float(self.hem_v_m)

    def controls(self, fraction_from: float, fraction_to: float) -> tuple[tuple[float, float], ...]:
        return ()


def _curved_hem(w_hip_m: float, hip_v_m: float, hem_v_m: float, lean_rad: float) -> CurvedHem:
    """The hem whose side seam leans ``lean_rad`` from the vertical and is as long as the centre's drop."""
    drop_m = hip_v_m - hem_v_m
    side = np.array([np.sin(lean_rad), -np.cos(lean_rad)])  # down the +U side seam
    corner = np.array([w_hip_m, hip_v_m]) + drop_m * side
    inward = np.array([side[1], -side[0]])  # square off the side seam, towards the centre line (-U, downwards)
    # the symmetric cubic's middle is 3/4 of the controls' offset from the corners: put it on the centre's hem
    reach_m = (hem_v_m - corner[1]) / (0.75 * inward[1]) if inward[1] < -1e-9 else 0.0
    return CurvedHem((float(corner[0]), float(corner[1])), tuple(float(x) for x in corner + reach_m * inward))


def level_hem(w_hip_m: float, hip_v_m: float, half_sweep_m: float, hem_v_m: float) -> CurvedHem | StraightHem:
    """The level hem of a panel whose side seam runs straight from its hip corner at half-width ``w_hip_m`` to the
    hem, ``half_sweep_m`` long on each side of the centre and ``hem_v_m`` high at it (the cut's length and hem
    girth both kept): curved where the side seam flares, straight where it does not."""
    if half_sweep_m <= w_hip_m + 1e-3:
        return StraightHem(half_sweep_m, hem_v_m)

    def half_length_m(lean_rad: float) -> float:
        hem = _curved_hem(w_hip_m, hip_v_m, hem_v_m, lean_rad)
        p0, controls, p1 = hem._bezier()
        t = np.linspace(0.5, 1.0, 65)[:, None]
        pts = ((1 - t) ** 3 * np.array(p0) + 3 * (1 - t) ** 2 * t * np.array(controls[0])
               + 3 * (1 - t) * t**2 * np.array(controls[1]) + t**3 * np.array(p1))
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())

    lo, hi = 0.0, np.radians(MAX_SIDE_LEAN_DEG)
    if half_length_m(hi) < half_sweep_m:
        return StraightHem(half_sweep_m, hem_v_m)
    for _ in range(50):  # the hem lengthens as the side seam leans out
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if half_length_m(mid) < half_sweep_m else (lo, mid)
    return _curved_hem(w_hip_m, hip_v_m, hem_v_m, 0.5 * (lo + hi))


def skirt_panel(name: str, cut: SkirtCut, arc: tuple[float, float]) -> PatternPanel:
    """Half the skirt (front or back), symmetric about U = 0, its top at the waistband seam. Each pleat's fabric
    is closed at the top as a tuck (its two halves of the top edge sewn to each other), so the band takes only
    the folded width and the pleat hangs open below."""
    intake = cut.pleats * cut.pleat_intake_m
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    w_top = 0.25 * cut.waist_girth_m + 0.5 * intake
    w_hip = max(0.25 * cut.hip_girth_m + 0.5 * intake, w_top)
    w_hem = 0.25 * cut.hem_girth_m + 0.5 * intake
    hip = min(cut.hip_y_m, top - 0.05)
    folds = _pleat_folds(cut, w_top) if cut.pleats else ()
    hem = level_hem(w_hip, hip, w_hem, cut.hem_y_m)
    corners = [hem.point(-1.0), hem.point(1.0), (w_hip, hip), (w_top, top)]
    labels = ["hem", "side_low_l", "side_high_l"]
    # the top edge runs right to left (counter-clockwise): plain stretches "top_<k>" (k from the right) and each
    # fold's two tuck halves
    for k, fold in enumerate(reversed(folds)):
        mid = 0.5 * (fold.u_from_m + fold.u_to_m)
        corners += [(fold.u_to_m, top), (mid, top), (fold.u_from_m, top)]
        labels += [f"top_{k}", f"tuck_{k}_a", f"tuck_{k}_b"]
    corners += [(-w_top, top), (-w_hip, hip)]
    labels += [f"top_{len(folds)}", "side_high_r", "side_low_r"]
    # the hip curve: the upper side seam bows out over the hips
    bow = (0.15 * (w_hip - w_top), 0.6 * (top - hip))
    n = len(corners)
    controls = {2: ((w_hip + bow[0], hip + bow[1]),), n - 2: ((-w_hip - bow[0], hip + bow[1]),)}
    placement = {"arc": arc, "max_abs_x_m": 0.3}
    if isinstance(hem, CurvedHem):
        controls[0] = hem.controls(-1.0, 1.0)
        placement["bottom_v_m"] = corners[0][1]  # the curved hem's middle dips below its corners' row
    return panel(name, corners, labels, Placement("torso", placement), controls, folds)


def folded_cuts(panel_: PatternPanel, band_half_width_m: float) -> list[float]:
    """Where each fold of ``panel_`` lands on a band of half-width ``band_half_width_m`` centred on U = 0 (the
    panel's top-left corner meets the band's left end)."""
    from pipeline.pattern.place import folded_width

    if not panel_.folds:
        return []
    top_v = panel_.corners_m[:, 1].max()
    left = panel_.corners_m[np.abs(panel_.corners_m[:, 1] - top_v) < 1e-9, 0].min()
    u0 = np.array([f.u_from_m for f in panel_.folds])
    return list(folded_width(panel_, u0) - folded_width(panel_, np.array([left]))[0] - band_half_width_m)


def skirt_pattern(cut: SkirtCut, kind: str = "skirt", design: dict | None = None) -> Pattern:
    front = skirt_panel("skirt_front", cut, FRONT_ARC)
    back = skirt_panel("skirt_back", cut, BACK_ARC)
    half = 0.25 * cut.waist_girth_m
    band_front = band_panel("band_front", 0.5 * cut.waist_girth_m, cut.waist_y_m, FRONT_ARC, "band", folded_cuts(front, half))
    band_back = band_panel("band_back", 0.5 * cut.waist_girth_m, cut.waist_y_m, BACK_ARC, "band", folded_cuts(back, half))
    stitches = side_seams(front, back, ("side_low", "side_high")) + side_seams(band_front, band_back, ("side",))
    stitches += band_joins(band_front, front) + band_joins(band_back, back)
    return Pattern(kind, (band_front, band_back, front, back), stitches, dict(design or {}))


def band_joins(band: PatternPanel, skirt: PatternPanel) -> tuple[PatternStitch, ...]:
    """The skirt's plain top stretches to the band's lower edge, and each pleat's tuck closed on itself."""
    n = sum(1 for e in skirt.edges if e.label.startswith("top_"))
    out = [stitch(band, f"join_{k}", skirt, f"top_{k}") for k in range(n)]
    out += [stitch(skirt, f"tuck_{k}_a", skirt, f"tuck_{k}_b") for k in range(len(skirt.folds))]
    return tuple(out)


def side_seams(front: PatternPanel, back: PatternPanel, names: tuple[str, ...]) -> tuple[PatternStitch, ...]:
    """Both side seams of a front and a back panel: an edge ``<name>_l`` is on a panel's +U end, ``<name>_r`` on
    its -U end; the front's +U end meets the back's -U end (both on the body's left)."""
    out = []
    for name in names:
        out.append(stitch(front, f"{name}_l", back, f"{name}_r"))
        out.append(stitch(back, f"{name}_l", front, f"{name}_r"))
    return tuple(out)


def _pleat_folds(cut: SkirtCut, w_top_m: float) -> tuple[Fold, ...]:
    """Pleats spread evenly over the top of a panel spanning [-w_top_m, w_top_m]: pleat k sits at (k + 1/2) / n of
    the folded width, after the ``pleat_intake_m`` of every earlier pleat."""
    n, d = cut.pleats, cut.pleat_intake_m
    folded_width_m = 2 * w_top_m - n * d
    starts = [-w_top_m + (k + 0.5) * folded_width_m / n + k * d for k in range(n)]
    return tuple(Fold(u0, u0 + d, cut.pleat_kind) for u0 in starts)
