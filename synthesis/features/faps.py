"""MPEG-4 facial animation parameters from head-stabilised markers (the paper's Section III-B).

Each FAP is a linear function of one feature point's displacement from the neutral pose, along one
face axis, in the FAP's unit (FAPU): ``value = sign * (p_t - p_neutral) . axis / (FAPU / 1024)``.
The neutral pose maps to zero and the range follows the data; unidirectional FAPs (open_jaw,
thrust_jaw) are clipped at zero. FAPUs are measured on the speaker's neutral face:

- ES: eye separation, between the eyelid markers LLID and RLID along the left axis;
- ENS: eye-nose separation, from the eyelid midpoint down to TNOSE along the up axis;
- MNS: mouth-nose separation, from TNOSE down to the mouth corners;
- MW: mouth width, between the mouth corners;
- IRISD: no marker sits on the iris, so IRISD = ES * 12 / 64 (a typical iris/eye-separation ratio);
- AU: 1e-5 rad, for the head FAPs 48-50 (pitch, yaw, roll), which come from the head pose.

The face axes come from the neutral face itself (left: mean of left-minus-right marker pairs; up:
forehead minus chin, made orthogonal; forward: their cross product, pointing out of the nose),
and the roles of the markers (inner/middle/outer brow, lip corners, upper and lower lip) from their
positions on those axes, so no coordinate convention of the capture system is assumed.
"""
from dataclasses import dataclass

import numpy as np

from ..corpus.base import MARKERS
from ..streams import N_FAPS

AU = 1e-5
IRISD_PER_ES = 12 / 64

# (FAP number, name, role, axis, sign, unit, unidirectional). Axes: "left" is the subject's left.
FAP_TABLE = (
    (3, "open_jaw", "jaw", "up", -1, "MNS", True),
    (4, "lower_t_midlip", "upper_mid", "up", -1, "MNS", False),
    (5, "raise_b_midlip", "lower_mid", "up", 1, "MNS", False),
    (6, "stretch_l_cornerlip", "corner_l", "left", 1, "MW", False),
    (7, "stretch_r_cornerlip", "corner_r", "left", -1, "MW", False),
    (8, "lower_t_lip_lm", "upper_l", "up", -1, "MNS", False),
    (9, "lower_t_lip_rm", "upper_r", "up", -1, "MNS", False),
    (10, "raise_b_lip_lm", "lower_l", "up", 1, "MNS", False),
    (11, "raise_b_lip_rm", "lower_r", "up", 1, "MNS", False),
    (12, "raise_l_cornerlip", "corner_l", "up", 1, "MNS", False),
    (13, "raise_r_cornerlip", "corner_r", "up", 1, "MNS", False),
    (14, "thrust_jaw", "jaw", "forward", 1, "MNS", True),
    (15, "shift_jaw", "jaw", "left", -1, "MW", False),
    (16, "push_b_lip", "lower_mid", "forward", 1, "MNS", False),
    (17, "push_t_lip", "upper_mid", "forward", 1, "MNS", False),
    (19, "close_t_l_eyelid", "lid_l", "up", -1, "IRISD", False),
    (20, "close_t_r_eyelid", "lid_r", "up", -1, "IRISD", False),
    (31, "raise_l_i_eyebrow", "brow_l_i", "up", 1, "ENS", False),
    (32, "raise_r_i_eyebrow", "brow_r_i", "up", 1, "ENS", False),
    (33, "raise_l_m_eyebrow", "brow_l_m", "up", 1, "ENS", False),
    (34, "raise_r_m_eyebrow", "brow_r_m", "up", 1, "ENS", False),
    (35, "raise_l_o_eyebrow", "brow_l_o", "up", 1, "ENS", False),
    (36, "raise_r_o_eyebrow", "brow_r_o", "up", 1, "ENS", False),
    (37, "squeeze_l_eyebrow", "brow_l_i", "left", -1, "ES", False),
    (38, "squeeze_r_eyebrow", "brow_r_i", "left", 1, "ES", False),
    (39, "puff_l_cheek", "cheek_l", "left", 1, "ES", False),
    (40, "puff_r_cheek", "cheek_r", "left", -1, "ES", False),
    (41, "lift_l_cheek", "cheek_l", "up", 1, "ENS", False),
    (42, "lift_r_cheek", "cheek_r", "up", 1, "ENS", False),
)
# The IEMOCAP lip markers sit on the outer lip contour, so the outer-lip FAPs 51-60 repeat the
# inner-lip FAPs 4-13 from the same markers.
FAP_TABLE += tuple((number + 47, name + "_o", *rest) for number, name, *rest in FAP_TABLE if 4 <= number <= 13)
HEAD_FAPS = {48: 0, 49: 2, 50: 1}           # FAP number -> column of head (pitch, roll, yaw)
PRODUCED_FAPS = tuple(sorted([row[0] for row in FAP_TABLE] + list(HEAD_FAPS)))

_PAIRS = ([(f"LC{i}", f"RC{i}") for i in range(1, 9)] + [(f"LBRO{i}", f"RBRO{i}") for i in range(1, 5)]
          + [(f"LBM{i}", f"RBM{i}") for i in range(4)] + [("LLID", "RLID"), ("LNSTRL", "RNSTRL"), ("LHD", "RHD")])


def _idx(names):
    return np.array([MARKERS.index(n) for n in names])


@dataclass
class FaceFrame:
    """Axes, FAPUs (mm per unit) and marker roles measured on one neutral face (55, 3)."""

    neutral: np.ndarray
    axes: dict       # "left"/"up"/"forward" -> unit vector (3,)
    fapu: dict       # "ES"/"ENS"/"MNS"/"MW"/"IRISD" -> mm per FAPU (distance / 1024)
    roles: dict      # role -> marker indices averaged for that feature point

    @classmethod
    def from_neutral(cls, neutral):
        neutral = np.asarray(neutral, dtype=float)
        left = np.mean([neutral[MARKERS.index(a)] - neutral[MARKERS.index(b)] for a, b in _PAIRS], axis=0)
        left /= np.linalg.norm(left)
        up = neutral[_idx(["FH1", "FH2", "FH3"])].mean(0) - neutral[_idx(["CH1", "CH2", "CH3"])].mean(0)
        up -= up.dot(left) * left
        up /= np.linalg.norm(up)
        forward = np.cross(left, up)
        if (neutral[MARKERS.index("TNOSE")] - neutral[:53].mean(0)).dot(forward) < 0:
            forward = -forward
        axes = {"left": left, "up": up, "forward": forward}
        roles = _roles(neutral, axes)

        def along(a, b, axis):
            return abs((neutral[roles[a]].mean(0) - neutral[roles[b]].mean(0)).dot(axes[axis]))

        tnose = [MARKERS.index("TNOSE")]
        roles["tnose"] = np.array(tnose)
        roles["eyes"] = _idx(["LLID", "RLID"])
        roles["corners"] = np.concatenate([roles["corner_l"], roles["corner_r"]])
        es = along("lid_l", "lid_r", "left")
        distances = {"ES": es, "ENS": along("eyes", "tnose", "up"), "MNS": along("tnose", "corners", "up"),
                     "MW": along("corner_l", "corner_r", "left"), "IRISD": es * IRISD_PER_ES}
        return cls(neutral, axes, {k: v / 1024 for k, v in distances.items()}, roles)

    def required_markers(self, roles):
        return sorted({MARKERS[i] for role in roles for i in self.roles[role]})


def _roles(neutral, axes):
    lateral = neutral @ axes["left"]
    height = neutral @ axes["up"]
    roles = {"jaw": _idx(["CH1", "CH2", "CH3"]), "lid_l": _idx(["LLID"]), "lid_r": _idx(["RLID"]),
             "cheek_l": _idx([f"LC{i}" for i in range(1, 9)]), "cheek_r": _idx([f"RC{i}" for i in range(1, 9)])}
    for side, prefix in (("l", "LBRO"), ("r", "RBRO")):
        brow = _idx([f"{prefix}{i}" for i in range(1, 5)])
        order = brow[np.argsort(np.abs(lateral[brow] - lateral[MARKERS.index("MNOSE")]))]
        roles[f"brow_{side}_i"], roles[f"brow_{side}_m"], roles[f"brow_{side}_o"] = order[:1], order[1:3], order[3:]
    mouth = _idx([f"Mou{i}" for i in range(1, 9)])
    by_side = mouth[np.argsort(lateral[mouth])]
    roles["corner_r"], roles["corner_l"] = by_side[:1], by_side[-1:]
    rest = by_side[1:-1]
    upper, lower = rest[np.argsort(-height[rest])][:3], rest[np.argsort(-height[rest])][3:]
    for name, lip in (("upper", upper), ("lower", lower)):
        ordered = lip[np.argsort(lateral[lip])]
        roles[f"{name}_r"], roles[f"{name}_mid"], roles[f"{name}_l"] = ordered[:1], ordered[1:2], ordered[2:]
    return roles


def markers_to_faps(xyz, frame, head=None):
    """FAPs from head-stabilised markers.

    xyz (T, 55, 3) in the neutral face's coordinates (NaN where missing); frame a FaceFrame; head
    (T, 3) pitch, roll, yaw in radians or None. Returns faps (T, 68) float (column k is FAP k+1) and
    mask (T, 68) bool, True where the FAP was produced from present markers.
    """
    T = len(xyz)
    faps = np.zeros((T, N_FAPS))
    mask = np.zeros((T, N_FAPS), dtype=bool)
    for number, _name, role, axis, sign, unit, unidirectional in FAP_TABLE:
        idx = frame.roles[role]
        disp = (xyz[:, idx] - frame.neutral[idx]).mean(axis=1) @ frame.axes[axis]
        value = sign * disp / frame.fapu[unit]
        if unidirectional:
            value = np.maximum(value, 0.0)
        ok = np.isfinite(value)
        faps[:, number - 1] = np.where(ok, value, 0.0)
        mask[:, number - 1] = ok
    if head is not None:
        for number, column in HEAD_FAPS.items():
            ok = np.isfinite(head[:, column])
            faps[:, number - 1] = np.where(ok, head[:, column] / AU, 0.0)
            mask[:, number - 1] = ok
    return faps, mask
