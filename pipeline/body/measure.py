"""Landmarks and tape measurements read off the posed body mesh (sections of the mesh, not anny's tables)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from pipeline.body.sections import central_component, count_pieces, section_components, tape_length_m

SCAN_STEP_M = 0.005
"""Height step of the section scans that locate crotch, armpits, waist, hips and chest."""


@dataclass(frozen=True)
class BodyMeasurements:
    """Tape measurements (metres) of the body in its dressing pose."""

    height_m: float
    neck_girth_m: float
    chest_girth_m: float
    waist_girth_m: float
    hip_girth_m: float
    shoulder_width_m: float
    """Outer breadth across the shoulders at the shoulder joints' height (deltoid to deltoid)."""
    arm_length_m: float
    """Shoulder joint -> elbow -> wrist joint."""
    inseam_m: float
    """Crotch to floor."""
    heights_m: dict[str, float]
    """Heights above the floor: neck_base, shoulder, armpit, chest, waist, hip, crotch, knee, ankle."""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "BodyMeasurements":
        return cls(**data)


def _scan(lo: float, hi: float) -> np.ndarray:
    return np.arange(lo, hi + 1e-9, SCAN_STEP_M)


def find_crotch_height(vertices: np.ndarray, faces: np.ndarray, joints: dict[str, np.ndarray]) -> float:
    """Highest height below the hip joints where the section splits into two legs (hands excluded)."""
    leg_band_m = abs(joints["knee_l"][0]) + 0.15
    for y in _scan(joints["knee_l"][1], joints["hip_l"][1])[::-1]:
        if count_pieces(vertices, faces, y, leg_band_m) >= 2:
            return float(y)
    raise ValueError("body: no leg split found between the knees and the hip joints")


def find_armpit_height(vertices: np.ndarray, faces: np.ndarray, joints: dict[str, np.ndarray]) -> float:
    """Highest height under the shoulders whose torso section does not reach into the arms."""
    reach_limit_m = abs(joints["shoulder_l"][0]) + 0.04
    last_clear = None
    for y in _scan(joints["spine_mid"][1], joints["shoulder_l"][1]):
        piece = central_component(section_components(vertices, faces, y))
        if piece is None or np.abs(piece[:, 0]).max() > reach_limit_m:
            break
        last_clear = float(y)
    if last_clear is None:
        raise ValueError("body: arms touch the torso at mid-spine height; expected an A-pose")
    return last_clear


def _girth_extreme(vertices, faces, lo: float, hi: float, largest: bool) -> tuple[float, float]:
    heights = _scan(lo, hi)
    girths = []
    for y in heights:
        piece = central_component(section_components(vertices, faces, y))
        girths.append(0.0 if piece is None else tape_length_m(piece))
    girths = np.asarray(girths)
    i = int(np.argmax(girths) if largest else np.argmin(girths))
    return float(heights[i]), float(girths[i])


def _outer_shoulder_x(vertices: np.ndarray, shoulder: np.ndarray, sign: float) -> float:
    near = (np.abs(vertices[:, 1] - shoulder[1]) < 0.02) & (np.abs(vertices[:, 2] - shoulder[2]) < 0.04)
    near &= sign * vertices[:, 0] > 0
    return float(np.max(sign * vertices[near, 0]))


def measure_body(
    vertices: np.ndarray, faces: np.ndarray, joints: dict[str, np.ndarray]
) -> tuple[BodyMeasurements, dict[str, np.ndarray]]:
    """Measurements and landmark points ([3] m each; the joints plus chest, waist, hips, crotch, armpits)."""
    crotch_y = find_crotch_height(vertices, faces, joints)
    armpit_y = find_armpit_height(vertices, faces, joints)
    waist_y, waist = _girth_extreme(vertices, faces, joints["hip_l"][1] + 0.08, armpit_y - 0.15, largest=False)
    hip_y, hip = _girth_extreme(vertices, faces, crotch_y + 0.05, waist_y - 0.05, largest=True)
    chest_y, chest = _girth_extreme(vertices, faces, waist_y + 0.08, armpit_y - 0.03, largest=True)
    neck_y = float(joints["neck_base"][1] + 0.02)
    neck_piece = central_component(section_components(vertices, faces, neck_y))
    neck = tape_length_m(neck_piece) if neck_piece is not None else 0.0
    shoulder_width = _outer_shoulder_x(vertices, joints["shoulder_l"], 1.0) + _outer_shoulder_x(
        vertices, joints["shoulder_r"], -1.0
    )
    arm_length = float(
        np.linalg.norm(joints["elbow_l"] - joints["shoulder_l"]) + np.linalg.norm(joints["wrist_l"] - joints["elbow_l"])
    )
    armpit_piece = central_component(section_components(vertices, faces, armpit_y))
    armpit_x = float(np.abs(armpit_piece[:, 0]).max())
    armpit_z = float(armpit_piece[:, 1].mean())

    def midline(y: float) -> np.ndarray:
        piece = central_component(section_components(vertices, faces, y))
        return np.array([0.0, y, float(piece[:, 1].mean())])

    landmarks = dict(joints)
    landmarks.update(
        chest=midline(chest_y),
        waist=midline(waist_y),
        hips=midline(hip_y),
        crotch=np.array([0.0, crotch_y, float(joints["hip_l"][2])]),
        armpit_l=np.array([armpit_x, armpit_y, armpit_z]),
        armpit_r=np.array([-armpit_x, armpit_y, armpit_z]),
    )
    heights = {
        "neck_base": float(joints["neck_base"][1]),
        "shoulder": float(joints["shoulder_l"][1]),
        "armpit": armpit_y,
        "chest": chest_y,
        "waist": waist_y,
        "hip": hip_y,
        "crotch": crotch_y,
        "knee": float(joints["knee_l"][1]),
        "ankle": float(joints["ankle_l"][1]),
    }
    measurements = BodyMeasurements(
        height_m=float(vertices[:, 1].max()),
        neck_girth_m=neck,
        chest_girth_m=chest,
        waist_girth_m=waist,
        hip_girth_m=hip,
        shoulder_width_m=shoulder_width,
        arm_length_m=arm_length,
        inseam_m=crotch_y,
        heights_m=heights,
    )
    return measurements, landmarks
