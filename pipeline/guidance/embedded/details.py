"""Garment details as relief (a height field in metres) and paint (a colour laid over the fabric).

Folds and hems are always there; the rest appear when the spec names them. Positions come from the garment
chart: openings by label (``neck``, ``waist``, ``hem``, ``arm_*``, ``leg_*``), the front at +Z, the sides at
theta = +-90 degrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.guidance.embedded.chart import GarmentFrame, Probe
from pipeline.parse.lexicon import BOTTOMS


@dataclass(frozen=True)
class DetailParams:
    """Seeded choices: fold count and phases, pocket offset, button spacing."""

    fold_count: int
    fold_phase: float
    fold_depth_m: float
    pocket_shift_m: float
    button_spacing_m: float
    pleat_period_m: float

    @classmethod
    def draw(cls, rng: np.random.Generator) -> "DetailParams":
        return cls(int(rng.integers(7, 13)), float(rng.uniform(0, 2 * np.pi)), float(rng.uniform(0.004, 0.009)),
                   float(rng.uniform(-0.015, 0.015)), float(rng.uniform(0.07, 0.10)), float(rng.uniform(0.035, 0.05)))


@dataclass
class DetailLayers:
    """Summed relief and the paint to lay over the fabric (weight in [0, 1], linear RGB)."""

    height_m: np.ndarray
    paint_weight: np.ndarray
    paint_linear: np.ndarray

    @classmethod
    def empty(cls, n: int) -> "DetailLayers":
        return cls(np.zeros(n), np.zeros(n), np.zeros((n, 3)))

    def paint(self, weight: np.ndarray, linear_rgb) -> None:
        weight = np.clip(weight, 0.0, 1.0)
        rgb = np.broadcast_to(np.asarray(linear_rgb, dtype=np.float64), self.paint_linear.shape)
        total = self.paint_weight + weight * (1.0 - self.paint_weight)
        mix = np.where(total > 0, weight / np.maximum(total, 1e-9), 0.0)[:, None]
        self.paint_linear = self.paint_linear * (1.0 - mix) + rgb * mix
        self.paint_weight = total


def _ramp(d: np.ndarray, width: float) -> np.ndarray:
    """1 for d <= 0, 0 for d >= width, smooth between."""
    t = np.clip(d / max(width, 1e-6), 0.0, 1.0)
    return 1.0 - t * t * (3.0 - 2.0 * t)


def _groove(d: np.ndarray, width: float) -> np.ndarray:
    """A narrow valley profile centred on d = 0 (1 at the centre)."""
    return np.exp(-0.5 * (d / max(width, 1e-6)) ** 2)


def _openings(frame: GarmentFrame, prefix: str) -> tuple[str, ...]:
    return tuple(label for label in frame.loops if label.startswith(prefix))


def folds(frame, probe, spec, p, layers):
    """Soft vertical folds hanging from the top, deepening towards the hem."""
    points = probe.points
    theta = frame.theta(points)
    drop = np.clip((frame.y_max_m - points[:, 1]) / max(frame.y_max_m - frame.y_min_m, 1e-3), 0.0, 1.0)
    wave = np.sin(p.fold_count * theta + p.fold_phase + 2.0 * np.sin(3.0 * points[:, 1]))
    layers.height_m += p.fold_depth_m * drop**1.5 * wave


def hems(frame, probe, spec, p, layers):
    """Turned-up hem band at the bottom openings: the turned-back fabric's thickness (2.5 mm) and the stitch line
    above it."""
    labels = _openings(frame, "hem") + _openings(frame, "leg")
    d = probe.loop_distance(labels)
    layers.height_m += 0.0025 * _ramp(d - 0.02, 0.004) - 0.0008 * _groove(d - 0.022, 0.0015)


def pleats(frame, probe, spec, p, layers):
    """Knife pleats: a sawtooth around the body below the waist (or the top of the garment)."""
    points = probe.points
    u, v = frame.uv(points)
    period = frame.snap_period(p.pleat_period_m)
    saw = np.mod(u / period, 1.0)
    top = frame.loop_height("waist") or frame.y_max_m
    below = np.clip((top - 0.04 - points[:, 1]) / 0.06, 0.0, 1.0)  # pleats open below a stitched-down yoke
    layers.height_m += 0.006 * below * (saw - 0.5)


def seams(frame, probe, spec, p, layers):
    """Side seams: the seam's ridge (1 mm, the seam allowance pressed under it) with its groove and a lighter
    topstitch line at theta = +-90 degrees."""
    points = probe.points
    theta = frame.theta(points)
    dist = frame.radius_m * np.minimum(np.abs(theta - np.pi / 2), np.abs(theta + np.pi / 2))
    layers.height_m += 0.001 * _groove(dist - 0.005, 0.003) - 0.0012 * _groove(dist, 0.002)
    layers.paint(0.5 * _groove(dist - 0.004, 0.0008), [0.8, 0.78, 0.7])


def _band_at(frame, probe, labels, width, layers, height):
    d = probe.loop_distance(labels)
    band = _ramp(d - width, 0.003)
    layers.height_m += height * band - 0.001 * _groove(d - width, 0.0015)
    return band


def waistband(frame, probe, spec, p, layers):
    """A raised band at the waist opening with its seam below."""
    points = probe.points
    _band_at(frame, probe, ("waist",), 0.04, layers, 0.002)


def cuffs(frame, probe, spec, p, layers):
    """Bands at the sleeve and leg ends."""
    points = probe.points
    _band_at(frame, probe, _openings(frame, "arm") + _openings(frame, "leg"), 0.05, layers, 0.002)


def collar(frame, probe, spec, p, layers):
    """A standing band round the neck opening: the collar's volume, 5 mm proud of the body fabric."""
    _band_at(frame, probe, ("neck",), 0.045, layers, 0.005)


def hood(frame, probe, spec, p, layers):
    """The hood's rolled edge and its fold behind the neck."""
    points = probe.points
    d = probe.loop_distance(("neck",))
    back = np.clip(-np.cos(frame.theta(points)), 0.0, 1.0)
    layers.height_m += back * (0.006 * _ramp(d - 0.08, 0.02) - 0.002 * _groove(d - 0.09, 0.004))
    layers.paint(0.35 * back * _ramp(d - 0.08, 0.01), [0.0, 0.0, 0.0])


def belt(frame, probe, spec, p, layers):
    """A dark leather belt at the waist with a metal buckle at the front."""
    points = probe.points
    d = probe.loop_distance(("waist",))
    strap = _ramp(d - 0.035, 0.002) * (d > 0.006)
    layers.height_m += 0.002 * strap
    layers.paint(strap, [0.03, 0.02, 0.015])
    front = np.abs(frame.theta(points)) * frame.radius_m
    layers.paint(strap * _ramp(front - 0.025, 0.003), [0.55, 0.5, 0.4])


def pockets(frame, probe, spec, p, layers):
    """Patch pockets: two at the hips on bottoms and dresses, one on the left chest on tops."""
    points = probe.points
    u, v = frame.uv(points)
    front = np.cos(frame.theta(points)) > 0.3
    if spec.category in BOTTOMS:
        top = (frame.loop_height("waist") or frame.y_max_m) - 0.08
        centres = [(-0.09, top - 0.07), (0.09, top - 0.07)]
    else:
        top = (frame.loop_height("neck") or frame.y_max_m) - 0.12
        centres = [(0.08, top - 0.06)]
    for cu, cv in centres:
        du, dv = np.abs(u - (cu + p.pocket_shift_m)), np.abs(v - cv)
        outside = np.maximum(du - 0.06, dv - 0.065)  # box signed distance (negative inside)
        inside = _ramp(outside, 0.002) * front
        # The patch's two layers and turned edge stand 2 mm proud; the edge's stitch line sinks 1 mm.
        layers.height_m += front * (0.002 * inside - 0.001 * _groove(outside, 0.0012))
        layers.paint(0.6 * front * _groove(outside + 0.004, 0.0007), [0.85, 0.8, 0.6])


def buttons(frame, probe, spec, p, layers):
    """A column of 3 mm buttons down the front centre (on the waistband for bottoms); on tops they sit on a
    placket, a 3 cm strip of doubled fabric 1.5 mm proud with its edges stitched."""
    points = probe.points
    u, v = frame.uv(points)
    front = np.cos(frame.theta(points)) > 0.5
    if spec.category in BOTTOMS:
        ys = np.array([(frame.loop_height("waist") or frame.y_max_m) - 0.02])
    else:
        top = (frame.loop_height("neck") or frame.y_max_m) - 0.05
        ys = top - p.button_spacing_m * np.arange(6)
        ys = ys[ys > frame.y_min_m + 0.05]
    if spec.category not in BOTTOMS and len(ys):
        along = (v < ys.max() + 0.05) & (v > ys.min() - 0.05)
        layers.height_m += 0.0015 * front * along * _ramp(np.abs(u) - 0.015, 0.002)
    dist = np.min(np.hypot(u[:, None], v[:, None] - ys[None, :]), axis=1) if len(ys) else np.full(len(u), np.inf)
    disc = _ramp(dist - 0.007, 0.0015) * front
    layers.height_m += 0.003 * disc * np.sqrt(np.clip(1.0 - (dist / 0.009) ** 2, 0.0, 1.0))
    layers.paint(disc, _button_colour(spec))


def zipper(frame, probe, spec, p, layers):
    """A metal zip down the front centre."""
    points = probe.points
    u, v = frame.uv(points)
    front = np.cos(frame.theta(points)) > 0.5
    top = frame.loop_height("neck") or frame.loop_height("waist") or frame.y_max_m
    length = 0.15 if spec.category in BOTTOMS else (top - frame.y_min_m)
    strip = _ramp(np.abs(u) - 0.005, 0.0015) * front * (v < top) * (v > top - length)
    teeth = 0.5 + 0.5 * np.sign(np.sin(2 * np.pi * v / 0.004))
    layers.height_m += 0.001 * strip
    layers.paint(strip * (0.7 + 0.3 * teeth), [0.45, 0.45, 0.47])


def straps(frame, probe, spec, p, layers):
    """Strap edges over the shoulders: a raised band along the upper half of each armhole."""
    points = probe.points
    labels = _openings(frame, "arm")
    d = probe.loop_distance(labels)
    upper = np.clip((points[:, 1] - (frame.y_max_m - 0.12)) / 0.05, 0.0, 1.0)
    layers.height_m += 0.0015 * upper * _ramp(d - 0.02, 0.003)


def ruffles(frame, probe, spec, p, layers):
    """Gathered ruffles along the bottom edge."""
    points = probe.points
    labels = _openings(frame, "hem") + _openings(frame, "leg")
    d = probe.loop_distance(labels)
    u, _ = frame.uv(points)
    period = frame.snap_period(0.018)
    layers.height_m += 0.004 * _ramp(d - 0.06, 0.01) * np.sin(2 * np.pi * u / period)


def lace_trim(frame, probe, spec, p, layers):
    """An off-white lace band along the bottom edge, with an open mesh."""
    points = probe.points
    labels = _openings(frame, "hem") + _openings(frame, "leg") + _openings(frame, "neck")
    d = probe.loop_distance(labels)
    u, v = frame.uv(points)
    band = _ramp(d - 0.03, 0.003)
    holes = np.clip(np.sin(2 * np.pi * u / 0.008) * np.sin(2 * np.pi * v / 0.008) * 3, 0, 1)
    layers.paint(band * (0.9 - 0.5 * holes), [0.85, 0.83, 0.78])


DETAILS = {
    "pleats": pleats, "seams": seams, "waistband": waistband, "cuffs": cuffs, "collar": collar, "hood": hood,
    "belt": belt, "pockets": pockets, "buttons": buttons, "zipper": zipper, "straps": straps, "ruffles": ruffles,
    "lace trim": lace_trim,
}
"""Spec detail name -> its layer function. Folds and hems are always applied."""


def detail_layers(frame: GarmentFrame, probe: Probe, spec, params: DetailParams,
                  buttons_sewn: bool = False) -> DetailLayers:
    """Relief and paint of every detail at the probe's points: folds, hems, then the spec's details in order.

    ``buttons_sewn``: the pattern sews buttons (the template already stands them off the cloth; the albedo paints
    them, ``sewn_button_paint``), so the ``buttons`` word's own column down the front is left out."""
    layers = DetailLayers.empty(len(probe.points))
    folds(frame, probe, spec, params, layers)
    hems(frame, probe, spec, params, layers)
    for name in spec.details:
        if not (buttons_sewn and name == "buttons"):
            DETAILS[name](frame, probe, spec, params, layers)
    return layers


def has_sewn_buttons(chart) -> bool:
    """Whether a print chart (a sewn garment's panel chart, or None) knows buttons the pattern sews."""
    return chart is not None and chart.buttons is not None and len(chart.buttons.panel) > 0


def sewn_button_paint(chart, points: np.ndarray, spec) -> tuple[np.ndarray, list[float]]:
    """Weight ``[N]`` and linear colour of the pattern's own buttons at ``points``, painted on the discs the sewing
    raised: dark on a light garment, light on a dark one, as the ``buttons`` word paints its column. Paint only (no
    relief), so only the albedo asks for it: the relief's many calls (each bent normal's two shifted probes) would
    project every point onto the pattern again for nothing."""
    return _ramp(chart.button_rim_distance_m(points), 0.0015), _button_colour(spec)


def _button_colour(spec) -> list[float]:
    return [0.02, 0.02, 0.02] if np.mean(spec.primary_srgb) > 0.3 else [0.8, 0.78, 0.72]
