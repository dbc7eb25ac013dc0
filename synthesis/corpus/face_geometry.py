"""A plausible neutral face for the IEMOCAP marker layout, its deformations, and rigid head motion.

Head coordinates in millimetres: x to the subject's left, y up, z forward (out of the face),
origin near the tip of the nose. Positions are hand-placed on an average adult face; they need
only be plausible, since the features measure displacements from each speaker's own neutral pose.

Euler convention (IEMOCAP's MOCAP_head column order is pitch, roll, yaw, in degrees):
``R = Rz(roll) @ Ry(yaw) @ Rx(pitch)`` with right-handed rotations about x, y, z. Positive pitch
moves the nose down, positive yaw turns it toward +x, positive roll lifts the left (+x) ear.
Raw (moving-head) markers are ``R @ p + t`` for head-frame markers ``p`` and translation ``t``.
"""
import numpy as np

from .base import MARKERS

# Rows of three along the midline, right to left.
_FOREHEAD = [(-28, 78, 2), (0, 82, 8), (28, 78, 2)]
_CHIN = [(-16, -66, 4), (0, -72, 8), (16, -66, 4)]
# Left-side markers; the right side mirrors x. Values: (x, y, z) in mm.
_LEFT = {
    "C": [(30, 8, -2), (47, 12, -12), (62, 4, -26), (34, -8, -4),
          (54, -12, -16), (40, -26, -8), (58, -32, -20), (46, -48, -14)],   # cheek LC1..8
    "LID": (32, 30, -4),
    "BM": [(18, -48, 6), (30, -44, 0), (22, -58, 4), (36, -56, -6)],        # below the mouth, on the jaw
    "BRO": [(14, 44, 4), (26, 47, 1), (38, 46, -4), (50, 41, -12)],         # eyebrow, inner to outer
    "HD": (78, 62, -62),                                                      # head band
}
_MIDLINE = {"MH": (0, 40, 6), "MNOSE": (0, 18, 16), "TNOSE": (0, 0, 28)}
_NOSTRIL = (15, -6, 12)
# Mouth ring Mou1..8: right corner, upper right, upper middle, upper left, left corner, lower left,
# lower middle, lower right.
_MOUTH = [(-26, -30, 6), (-12, -23, 14), (0, -22, 16), (12, -23, 14),
          (26, -30, 6), (12, -38, 13), (0, -40, 14), (-12, -38, 13)]


def _mirror(p):
    return (-p[0], p[1], p[2])


def neutral_face():
    """The average neutral face: (55, 3) float, rows in ``MARKERS`` order."""
    pos = {}
    for i, (fh, ch) in enumerate(zip(_FOREHEAD, _CHIN), 1):
        pos[f"FH{i}"], pos[f"CH{i}"] = fh, ch
    for i, p in enumerate(_LEFT["C"], 1):
        pos[f"LC{i}"] = p
        pos[f"RC{i}"] = _mirror(p)
    pos["LLID"], pos["RLID"] = _LEFT["LID"], _mirror(_LEFT["LID"])
    pos.update(_MIDLINE)
    pos["LNSTRL"], pos["RNSTRL"] = _NOSTRIL, _mirror(_NOSTRIL)
    for i, p in enumerate(_LEFT["BM"]):
        pos[f"LBM{i}"] = p
        pos[f"RBM{i}"] = _mirror(p)
    for i, p in enumerate(_LEFT["BRO"], 1):
        pos[f"LBRO{i}"] = p
        pos[f"RBRO{i}"] = _mirror(p)
    for i, p in enumerate(_MOUTH, 1):
        pos[f"Mou{i}"] = p
    pos["LHD"], pos["RHD"] = _LEFT["HD"], _mirror(_LEFT["HD"])
    return np.array([pos[m] for m in MARKERS], dtype=float)


def speaker_face(rng, gender):
    """One speaker's neutral face: the average face scaled by gender and person, plus small
    per-marker offsets (marker placement differs between sessions). (55, 3) float."""
    scale = (0.93 if gender == "F" else 1.0) * rng.uniform(0.96, 1.04, size=3)
    return neutral_face() * scale + rng.normal(0.0, 1.2, size=(len(MARKERS), 3))


def index(names):
    """Row indices of marker ``names`` in ``MARKERS``."""
    return np.array([MARKERS.index(n) for n in names])


BROW_L = index([f"LBRO{i}" for i in range(1, 5)])
BROW_R = index([f"RBRO{i}" for i in range(1, 5)])
LIDS = index(["LLID", "RLID"])
JAW = index(["CH1", "CH2", "CH3"] + [f"{s}BM{i}" for s in "LR" for i in range(4)])
LOWER_LIP = index(["Mou6", "Mou7", "Mou8"])
UPPER_LIP = index(["Mou2", "Mou3", "Mou4"])
CORNERS = index(["Mou1", "Mou5"])
LOWER_CHEEK = index(["LC6", "LC7", "LC8", "RC6", "RC7", "RC8"])
FOREHEAD = index(["FH1", "FH2", "FH3"])


def deform(face, brow, blink, jaw, smile, pucker):
    """Non-rigid facial motion in head coordinates.

    face (55, 3) neutral pose; brow (T, 8) vertical eyebrow displacement in mm for LBRO1..4 then
    RBRO1..4; blink (T, 2) eyelid closure in mm (left, right); jaw (T,) jaw opening in mm;
    smile (T,) and pucker (T,) lip-corner spread and lip protrusion in mm. Returns (T, 55, 3).
    """
    T = len(jaw)
    xyz = np.repeat(face[None], T, axis=0)
    xyz[:, BROW_L, 1] += brow[:, :4]
    xyz[:, BROW_R, 1] += brow[:, 4:]
    # The forehead skin rides up a little with the brows.
    xyz[:, FOREHEAD, 1] += 0.25 * brow.mean(axis=1, keepdims=True)
    xyz[:, LIDS, 1] -= blink
    xyz[:, LIDS, 2] += 0.15 * blink
    # The jaw rotates about a hinge behind and above the mouth: down and slightly back.
    xyz[:, JAW, 1] -= jaw[:, None]
    xyz[:, JAW, 2] -= 0.2 * jaw[:, None]
    xyz[:, LOWER_LIP, 1] -= 0.8 * jaw[:, None]
    xyz[:, UPPER_LIP, 1] += 0.1 * jaw[:, None]
    xyz[:, CORNERS, 1] -= 0.4 * jaw[:, None]
    xyz[:, LOWER_CHEEK, 1] -= 0.3 * jaw[:, None]
    side = np.sign(face[CORNERS, 0])
    xyz[:, CORNERS, 0] += side * (smile - 0.6 * pucker)[:, None]
    xyz[:, CORNERS, 1] += 0.5 * smile[:, None]
    xyz[:, UPPER_LIP, 2] += pucker[:, None]
    xyz[:, LOWER_LIP, 2] += pucker[:, None]
    return xyz


def rotation_matrices(pitch, roll, yaw):
    """Rotation matrices for angles in degrees, each (T,): (T, 3, 3), ``R = Rz(roll) Ry(yaw) Rx(pitch)``."""
    p, r, y = (np.radians(np.asarray(a, dtype=float)) for a in (pitch, roll, yaw))
    T = p.shape[0]
    one, zero = np.ones(T), np.zeros(T)

    def stack(rows):
        return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)

    rx = stack([[one, zero, zero], [zero, np.cos(p), -np.sin(p)], [zero, np.sin(p), np.cos(p)]])
    ry = stack([[np.cos(y), zero, np.sin(y)], [zero, one, zero], [-np.sin(y), zero, np.cos(y)]])
    rz = stack([[np.cos(r), -np.sin(r), zero], [np.sin(r), np.cos(r), zero], [zero, zero, one]])
    return rz @ ry @ rx


def apply_head_motion(xyz, head):
    """Move head-frame markers with the head. xyz (T, 55, 3) mm; head (T, 6) pitch, roll, yaw
    (degrees), tra_x, tra_y, tra_z (mm). Returns raw markers (T, 55, 3): ``R_t p + t_t``."""
    rot = rotation_matrices(head[:, 0], head[:, 1], head[:, 2])
    return np.einsum("tij,tmj->tmi", rot, xyz) + head[:, None, 3:6]
