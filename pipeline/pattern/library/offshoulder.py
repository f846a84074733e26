"""The off-shoulder neckline: one wide loop across the front above the bust, over the upper arms below the
shoulder points and across the back over the shoulder blades, so the shoulders (the acromion and the top of the
shoulder line) are bare and the sleeves hang from the arms.

It is the raglan construction (pipeline.pattern.library.raglan) cut lower: the front and the back are cut
straight across ``OFF_SHOULDER_ABOVE_ARMPIT_M`` above the armpit, their raglan seams running from the underarm
up to that edge; each sleeve's top is cut across the upper arm between its two raglan edges, below the shoulder
joint. No shoulder seam: the four top edges (front, sleeve, back, sleeve) make the neckline.

What holds it up is its edge: a casing (``casing_panel``), a band sewn round the whole loop, stiffened so it
keeps its length (an elastic turned in a casing grips by being shorter than the body under it and stiff along
its length), cut ``CASING_GRIP`` x the path the loop is laid on, the panels' edges gathered onto it.
The body's girth round the chest and upper arms grows downwards (the reference body's tape: 1.003 m at 1.30 m,
1.057 m at 1.28 m, 1.106 m at the edge's 1.26 m, 1.196 m at 1.23 m): a band that holds its length cannot slide
down over the arms. It hangs from the upper arms, the front and the back from it, and it comes to rest 3-6 cm
under its cut at the centre front and back (the plain raglan's neckline: 2-2.6 cm), where a longer settle leaves it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, mirrored, panel, relabel, stitch
from pipeline.pattern.library.sleeves import cuff_panel, cuff_stitches
from pipeline.pattern.library.raglan import edge_length_m, raglan_sleeve_panel, raglan_stitches, rise_for
from pipeline.pattern.library.tops import BodiceCut, SleeveCut
from pipeline.pattern.model import Pattern, PatternPanel, PatternStitch, Placement

OFF_SHOULDER_ABOVE_ARMPIT_M = 0.035
"""The front's and the back's top edge are cut this far above the body's armpit: 1.258 m on the reference body,
7 cm above the bust (1.19 m), 3 cm under the acromion's height (1.29 m) and 5-9 cm under the top of the shoulder
line (1.30-1.34 m over |x| 0.16-0.22 m)."""
FRONT_DIP_M = 0.012
"""The front's top edge dips this much at the centre front (a straight edge across the bust's hollow reads as a
ridge; a shallow curve lies on the chest)."""
RAGLAN_INSET_M = 0.045
"""The front's and the back's top corners sit this far in from the chest width (pattern U): the raglan seam
runs from the underarm almost straight up the armpit's fold to the neckline (about 10 cm)."""
NECK_EASE = 1.1
"""The panels' top edges together are this much longer than the path the neckline lies on (the body's girth
there, 12 mm off the skin): gathered onto the shorter casing, the fabric under it is not stretched."""
SLEEVE_TOP_SHARE = (0.3, 0.9)
"""Bounds of a sleeve's top edge over its width at the underarm (the rest of the neckline's length, after the
front's and the back's tops, is the two sleeves' tops: 0.74 x for a blouse on the reference body)."""
SLEEVE_TOP_BELOW_JOINT_M = 0.09
"""The sleeve's top row is laid this far down the arm from the shoulder joint: round the top of the arm it starts
at 1.24 m, 5 cm under the acromion's height (1.29 m), and the casing's pull takes it 2 cm up the arm as it settles
(laid 7.5 cm down, it settled at 1.27-1.29 m, over the acromion)."""
CASING_HEIGHT_M = 0.025
CASING_GRIP = 0.95
"""The casing's length over the path the neckline is laid on (the body's tape girth round the chest and upper
arms at the edge's height, 12 mm off the skin: 1.18 m on the reference body; the casing 1.127 m, 2% longer than
the tape, 5% shorter than the path). Shorter, it pulls itself up the slope of the shoulders: 0.91 (with the
sleeve's top laid 10 cm down the arm) took its stretches over the arms 4 cm up and 4 cm in towards the neck, to
1.27 m at |x| 0.20 m; longer, the front and back sag between the arms: 0.97 put the centre front's casing 72 mm
under the edge's height (a white off-shoulder blouse, seed 0, interfaced x10)."""
CASING_STRETCH_SCALE = 40.0
"""The casing's stretch stiffness over its fabric's: an elastic in a turned casing barely gives under the
garment's weight. A waistband's interfacing (x10) let it stretch 3% and the front and back sag between the arms:
the blouse's front/back tops settled 49/63 mm under their cut, the dress's 62/74 mm; at x40 (1-1.6% stretch)
31/47 and 39/57 mm, and 72 frames of settling instead of 24 leave them there (31/48 mm: it does not creep down).
The plain raglan sweatshirt's neckline settles 26/20 mm under its cut."""
CASING_MESH_SCALE = 0.5
"""The casing is meshed at this fraction of the garment's edge length (three rows of triangles across its
2.5 cm)."""


@dataclass(frozen=True)
class OffShoulderCut:
    top_y_m: float
    """Height of the front's and the back's top edge."""
    front_top_half_m: float
    """Half the front's top edge (pattern U of its top corners); the back's is the same."""
    girth_m: float
    """The body's tape girth round the chest and upper arms at ``top_y_m`` (one section: the arms join the
    torso above the armpits)."""
    sleeve_top_m: float
    """Each sleeve's top edge: what the neckline's length (``NECK_EASE`` x the path) leaves after the front's and
    the back's tops."""


def off_shoulder_cut(body, bodice: BodiceCut, sleeve: SleeveCut) -> OffShoulderCut:
    """Where the neckline runs on ``body`` for ``bodice``: its height, the bodice's top corners, the girth the
    casing is cut to."""
    from pipeline.body.sections import section_components, tape_length_m

    top_y = float(body.measurements.heights_m["armpit"]) + OFF_SHOULDER_ABOVE_ARMPIT_M
    pieces = section_components(body.vertices, body.faces, top_y)
    girth = float(tape_length_m(min(pieces, key=lambda p: abs(float(p[:, 0].mean())))))
    top_half = float(bodice.chest_half_m - RAGLAN_INSET_M)
    edges_m = NECK_EASE * neckline_path_m(girth)
    lo, hi = SLEEVE_TOP_SHARE
    sleeve_top = float(np.clip(0.5 * (edges_m - 4.0 * top_half), lo * sleeve.bicep_m, hi * sleeve.bicep_m))
    return OffShoulderCut(top_y_m=top_y, front_top_half_m=top_half, girth_m=girth, sleeve_top_m=sleeve_top)


def off_shoulder_bodice_panel(name: str, bodice: BodiceCut, cut: OffShoulderCut, front: bool) -> PatternPanel:
    """A front or back cut straight across at ``cut.top_y_m`` (``neck_p`` / ``neck_m`` from each top corner to
    the centre), its raglan seams (``raglan_p`` / ``raglan_m``) from the side seam's top up to the corners,
    scooped at the underarm as a set-in armhole is."""
    w_hem, w_c, y_hem, y_as = bodice.hem_half_m, bodice.chest_half_m, bodice.hem_y_m, bodice.armpit_seam_y_m
    x_t, y_t = cut.front_top_half_m, cut.top_y_m
    y_c = y_t - (FRONT_DIP_M if front else 0.0)
    # level out of the underarm, then up to the top corner: the scoop opens the armhole round the arm
    raglan_p = ((x_t + 0.45 * (w_c - x_t), y_as), (x_t + 0.05 * (w_c - x_t), y_as + 0.5 * (y_t - y_as)))
    neck_p = ((0.5 * x_t, y_c),)
    corners = [(-w_hem, y_hem), (w_hem, y_hem), (w_c, y_as), (x_t, y_t), (0.0, y_c), (-x_t, y_t), (-w_c, y_as)]
    labels = ["hem", "side_p", "raglan_p", "neck_p", "neck_m", "raglan_m", "side_m"]
    mirror = lambda ctrl: tuple((-u, v) for u, v in reversed(ctrl))  # noqa: E731
    controls = {2: raglan_p, 3: neck_p, 4: mirror(neck_p), 5: mirror(raglan_p)}
    placement = {"arc": FRONT_ARC if front else BACK_ARC, "top_v_m": y_as, "max_abs_x_m": bodice.max_abs_x_m,
                 "ring": "torso"}
    return panel(name, corners, labels, Placement("torso", placement), controls)


def off_shoulder_sleeves(sleeve: SleeveCut, cut: OffShoulderCut, front: PatternPanel,
                         back: PatternPanel) -> tuple[PatternPanel, PatternPanel]:
    """(left, right) sleeves whose raglan edges are cut to the bodice's seams and whose top (``cut.sleeve_top_m``)
    crosses the upper arm; laid with the top row ``SLEEVE_TOP_BELOW_JOINT_M`` down the arm
    from the shoulder joint (the length below the underarm shortened by as much as the underarm moved down the
    arm, so the cuff stays where the sleeve length puts it)."""
    top_half = 0.5 * cut.sleeve_top_m
    rise_f = rise_for(sleeve, edge_length_m(front, "raglan_p"), True, top_half, top_half)
    rise_b = rise_for(sleeve, edge_length_m(back, "raglan_m"), False, top_half, top_half)
    below_joint = max(rise_f, rise_b) + SLEEVE_TOP_BELOW_JOINT_M
    # the set-in sleeve's underarm is its cap height below the joint; this one's is ``below_joint``
    length = max(sleeve.length_m + sleeve.cap_height_m - below_joint, 0.04)
    laid = replace(sleeve, length_m=length, cap_height_m=below_joint)
    left = raglan_sleeve_panel("sleeve_l", laid, top_half, top_half, rise_f, rise_b, "arm_l")
    right = mirrored(left, "sleeve_r")
    right = replace(right, placement=Placement("limb", dict(left.placement.params, limb="arm_r")))
    return left, right


def neckline_path_m(girth_m: float) -> float:
    """Length of the path the neckline is laid on: the body's tape girth there, grown by the placement's
    clearance all round."""
    from pipeline.pattern.place import CLEARANCE_M

    return girth_m + 2.0 * np.pi * CLEARANCE_M


def casing_length_m(girth_m: float) -> float:
    return CASING_GRIP * neckline_path_m(girth_m)


def casing_panel(segment_lengths_m: list[float], girth_m: float) -> PatternPanel:
    """The casing for a neckline of edges ``segment_lengths_m`` (in the order its lower edge runs, from the
    centre back round): its lower edge ``join_<k>`` stretches, each the edge's length scaled so the whole is
    ``casing_length_m(girth_m)``; its ends (``end_p``, ``end_m``) sewn to each other at the centre back; its top
    the ``neck`` opening. Placed standing off the neckline (a collar's placement, rising), its stretch
    stiffness ``CASING_STRETCH_SCALE`` x the fabric's."""
    scale = casing_length_m(girth_m) / float(sum(segment_lengths_m))
    stops = np.concatenate([[0.0], np.cumsum(np.asarray(segment_lengths_m) * scale)])
    total, h = float(stops[-1]), CASING_HEIGHT_M
    corners = [(float(u), 0.0) for u in stops] + [(total, h), (0.0, h)]
    labels = [f"join_{k}" for k in range(len(segment_lengths_m))] + ["end_p", "neck", "end_m"]
    placement = Placement("collar", {"base_v_m": 0.0, "rise": 1.0, "spread": 0.2, "front_spread": 0.0,
                                     "stretch_scale": CASING_STRETCH_SCALE})
    return replace(panel("casing", corners, labels, placement), mesh_scale=CASING_MESH_SCALE)


def casing_stitches(casing: PatternPanel, neck_loop: list[tuple[PatternPanel, str]]) -> tuple[PatternStitch, ...]:
    """The casing's stretch k to the loop's edge n - 1 - k (face to face, as a collar), each edge gathered onto
    its stretch by their lengths' ratio; the casing's ends to each other."""
    n = len(neck_loop)
    out = []
    for k in range(n):
        p, label = neck_loop[n - 1 - k]
        gather = edge_length_m(p, label) / edge_length_m(casing, f"join_{k}")
        out.append(stitch(casing, f"join_{k}", p, label, gather=gather))
    return (*out, stitch(casing, "end_p", casing, "end_m"))


def off_shoulder_top_pattern(kind: str, bodice: BodiceCut, sleeve: SleeveCut, body, cuffs: bool = False,
                             sleeve_top_scale: float = 1.0, design: dict | None = None) -> Pattern:
    """An off-shoulder top (or a dress's bodice): front, back, two sleeves in raglan seams, and the casing round
    the neckline they make, and cuff bands when ``cuffs``; the sleeves' tops ``sleeve_top_scale`` x what the
    neckline's length gives them (a puff sleeve's fullness, gathered into the casing). Openings: the casing's top
    (``neck``), the sleeves' (or cuffs') ends, the hem."""
    cut = off_shoulder_cut(body, bodice, sleeve)
    cut = replace(cut, sleeve_top_m=cut.sleeve_top_m * sleeve_top_scale)
    front = off_shoulder_bodice_panel("front", bodice, cut, True)
    back = off_shoulder_bodice_panel("back", bodice, cut, False)
    sleeve_l, sleeve_r = off_shoulder_sleeves(sleeve, cut, front, back)
    stitches = list(raglan_stitches(front, back, sleeve_l, sleeve_r))
    # from the centre back round to it: the back's -U half leaves the centre back, as the panels' outlines run
    neck_loop = [(back, "neck_m"), (sleeve_l, "neck"), (front, "neck_p"), (front, "neck_m"), (sleeve_r, "neck"),
                 (back, "neck_p")]
    casing = casing_panel([edge_length_m(p, label) for p, label in reversed(neck_loop)], cut.girth_m)
    stitches += casing_stitches(casing, neck_loop)
    panels = [front, back]
    if cuffs:
        cuff_l, cuff_r = cuff_panel("cuff_l", sleeve, "arm_l"), cuff_panel("cuff_r", sleeve, "arm_r")
        stitches += cuff_stitches(sleeve_l, cuff_l) + cuff_stitches(sleeve_r, cuff_r)
        panels += [sleeve_l, sleeve_r, cuff_l, cuff_r]
    else:
        panels += [relabel(sleeve_l, {"cuff": "arm_l"}), relabel(sleeve_r, {"cuff": "arm_r"})]
    return Pattern(kind, (*panels, casing), tuple(stitches), dict(design or {}))


def styled_off_shoulder_sleeve(sleeve: SleeveCut, style: str, cuffs: bool) -> tuple[SleeveCut, float]:
    """The sleeve cut for ``style`` and the scale of its top (``puff``: wider at the underarm and the top by the
    set-in puff's factor, the top gathered into the casing with the rest of the neckline; ``bell``: the hem flared
    as a set-in bell's; ``set_in`` and ``raglan`` as cut), shortened by the cuff band when it has one."""
    from pipeline.pattern.library.sleeves import BELL_FLARE, CUFF_HEIGHT_M, PUFF_BICEP

    top_scale = 1.0
    if style == "puff":
        sleeve, top_scale = replace(sleeve, bicep_m=sleeve.bicep_m * PUFF_BICEP), PUFF_BICEP
    elif style == "bell":
        sleeve = replace(sleeve, cuff_m=max(sleeve.cuff_m, sleeve.bicep_m) * BELL_FLARE)
    if cuffs:
        sleeve = replace(sleeve, length_m=max(sleeve.length_m - CUFF_HEIGHT_M, 0.04))
    return sleeve, top_scale
