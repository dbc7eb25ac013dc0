"""The avatar: a procedural MPEG-4-style head and shoulders, built in numpy, with its feature points.

Head frame, metres: x towards the avatar's left, y up, z out of the face; the pupils are on y = 0.
The skin is a loft of horizontal cross-sections (crown to shoulders), sculpted with smooth bumps
(nose, brow ridge, cheeks, lips, chin, ears), split along the mouth line so that the jaw can open.
Eyeballs (white, iris, pupil) sit in sockets; four eyelid shells close over them; teeth and a dark
mouth cavity sit behind the lips. Everything is one triangle mesh with per-vertex colours (sRGB)
and a per-vertex material code used by the shading.

Feature points (``Head.fp``) follow ISO/IEC 14496-2 numbering (left = the avatar's left, +x):
2.1 chin, 2.2-2.9 inner lip contour, 2.10 chin boss, 3.1-3.4 eyelids, 3.5/3.6 pupils,
4.1-4.6 eyebrows, 5.1-5.4 cheeks, 7.1 top of the spine (head pivot), 8.1-8.8 outer lip contour,
9.1-9.3 nose, 9.15 nose base, 10.1-10.4 ears.
"""
import functools
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

# Parts (per-vertex codes)
SKIN, EYEBALL, LID, TEETH, CAVITY = range(5)
# Materials (per-vertex codes) for the shading
M_SKIN, M_LIP, M_HAIR, M_BROW, M_EYE, M_TEETH, M_CAVITY, M_CLOTH = range(8)

SKIN_RGB = (0.86, 0.66, 0.55)
LIP_RGB = (0.72, 0.40, 0.40)
HAIR_RGB = (0.20, 0.13, 0.09)
BROW_RGB = (0.24, 0.16, 0.11)
CLOTH_RGB = (0.22, 0.28, 0.40)

MOUTH_Y = -0.072        # mouth line
MOUTH_HALF = 0.025      # half the mouth width (inner corners)
EYE_X = 0.032           # pupils at x = +-EYE_X
EYE_RADIUS = 0.0118
LID_GAP = 0.0007        # eyelid shell radius over the eyeball's
LID_OPEN = {"upper": np.radians(31.0), "lower": np.radians(-24.0)}
LID_CORNER = np.radians(-4.0)       # elevation of the eye corners
LID_CORNER_AZ = np.radians(62.0)    # azimuth of the eye corners
LID_SPAN = np.radians(150.0)        # each shell reaches this far from its edge round the eyeball
JAW_PIVOT = np.array([0.0, -0.030, -0.005])   # near the temporomandibular joints
NECK_PIVOT = np.array([0.0, -0.080, -0.030])  # FP 7.1, top of the spine


def smoothstep(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3 - 2 * t)


def _gauss(u):
    return np.exp(-u * u)


def _inverse_cdf(lo, hi, n, density):
    grid = np.linspace(lo, hi, 4001)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density(grid[1:]) + density(grid[:-1])))])
    return np.interp(np.linspace(0, 1, n), cdf / cdf[-1], grid)


# ---- the loft: cross-section profiles over height -------------------------------------------------
#           y      half-width  front   back   front taper
_PROFILE = np.array([
    [0.128, 0.004, 0.004, 0.004, 0.0],
    [0.122, 0.033, 0.030, 0.044, 0.0],
    [0.110, 0.056, 0.046, 0.072, 0.0],
    [0.090, 0.070, 0.066, 0.090, 0.0],
    [0.060, 0.077, 0.082, 0.101, 0.0],
    [0.030, 0.079, 0.092, 0.105, 0.04],
    [0.000, 0.078, 0.092, 0.104, 0.08],
    [-0.030, 0.076, 0.097, 0.098, 0.13],
    [-0.050, 0.072, 0.100, 0.090, 0.18],
    [-0.070, 0.066, 0.099, 0.078, 0.25],
    [-0.090, 0.059, 0.094, 0.066, 0.33],
    [-0.105, 0.052, 0.089, 0.060, 0.40],
    [-0.116, 0.048, 0.080, 0.058, 0.42],
    [-0.124, 0.049, 0.062, 0.058, 0.32],
    [-0.132, 0.054, 0.045, 0.058, 0.15],
    [-0.150, 0.060, 0.043, 0.059, 0.03],
    [-0.172, 0.064, 0.046, 0.063, 0.0],
    [-0.190, 0.092, 0.056, 0.070, 0.0],
    [-0.210, 0.145, 0.070, 0.080, 0.0],
    [-0.240, 0.185, 0.085, 0.090, 0.0],
    [-0.300, 0.205, 0.095, 0.095, 0.0],
])
# monotone cubic interpolation: linear interpolation would crease the surface at every knot
_PROFILE_FN = PchipInterpolator(-_PROFILE[:, 0], _PROFILE[:, 1:], axis=0)
_NECK_Z = 0.040  # z of the front of the neck: behind it the jaw does not move


def _profile(y):
    p = _PROFILE_FN(np.clip(-np.asarray(y, float), -_PROFILE[0, 0], -_PROFILE[-1, 0]))
    return [p[..., k] for k in range(4)]


def _section(y, alpha):
    """Points (x, z) of the bare cross-section at heights ``y`` and angles ``alpha`` (0 = front)."""
    a, f, b, taper = _profile(y)
    s, c = np.sin(alpha), np.cos(alpha)
    front = c > 0
    # superellipse: flatter face and sides than an ellipse
    ps = np.sign(s) * np.abs(s) ** 0.8
    pc = np.sign(c) * np.abs(c) ** np.where(front, 0.75, 0.9)
    x = a * ps * (1 - taper * np.where(front, c, 0) ** 2)
    z = np.where(front, f, b) * pc
    return x, z


def _front_relief(x, y):
    """z displacement of the face (nose, brows, cheeks, lips, chin, sockets) at front points (x, y)."""
    ax = np.abs(x)
    d = np.zeros_like(x)
    # brow ridge and forehead
    d += 0.0045 * _gauss(ax / 0.055) * _gauss((y - 0.020) / 0.010)
    # nose: a ridge rising from the bridge to the tip, then the wings
    t = np.clip((0.012 - y) / (0.012 + 0.036), 0, 1)        # 0 at the bridge, 1 at the tip
    height = 0.004 + 0.020 * t ** 1.3
    under = smoothstep((y + 0.050) / 0.014)                 # the underside returns to the lip
    width = 0.0046 + 0.0048 * t ** 2
    d += height * under * _gauss(ax / width) * (y < 0.018) * smoothstep((0.018 - y) / 0.008)
    d += 0.0075 * _gauss((ax - 0.0135) / 0.0058) * _gauss((y + 0.041) / 0.0065)   # alae
    d -= 0.003 * _gauss((ax - 0.0105) / 0.004) * _gauss((y + 0.048) / 0.003)      # nostril shadows
    # cheekbones and the nasolabial folds
    d += 0.007 * _gauss((ax - 0.046) / 0.016) * _gauss((y + 0.024) / 0.014)
    d -= 0.002 * _gauss((ax - 0.026 - 0.3 * (-0.045 - y)) / 0.004) * _gauss((y + 0.058) / 0.012)
    # philtrum and the upper lip
    d += 0.0035 * _gauss(ax / 0.018) * _gauss((y + 0.060) / 0.008)
    d -= 0.0010 * _gauss(ax / 0.0025) * _gauss((y + 0.058) / 0.005)
    lip_span = np.sqrt(np.clip(1 - (ax / (MOUTH_HALF + 0.002)) ** 2, 0, 1))
    d += 0.0045 * lip_span * _gauss((y - MOUTH_Y - 0.0035) / 0.0035)            # upper vermilion
    d += 0.0055 * lip_span * _gauss((y - MOUTH_Y + 0.0050) / 0.0045)            # lower vermilion
    d -= 0.0020 * lip_span * _gauss((y - MOUTH_Y) / 0.0012)                     # the lips' seam
    # labiomental fold and chin
    d -= 0.0025 * _gauss(ax / 0.02) * _gauss((y + 0.088) / 0.004)
    d += 0.0060 * _gauss(ax / 0.017) * _gauss((y + 0.104) / 0.010)
    return d


def _lip_colour_mask(x, y):
    ax = np.abs(x)
    span = np.sqrt(np.clip(1 - (ax / (MOUTH_HALF + 0.003)) ** 2, 0, 1))
    bow = 1 - 0.2 * _gauss(ax / 0.003)  # the dip of the Cupid's bow
    top = MOUTH_Y + 0.0078 * span * bow
    bottom = MOUTH_Y - 0.0105 * span
    return smoothstep((top - y) / 0.0012 + 0.5) * smoothstep((y - bottom) / 0.0015 + 0.5) * smoothstep(span / 0.3)


def _brow_line(ax):
    """Centre height and half thickness of the eyebrow over |x| = ax."""
    u = np.clip((ax - 0.012) / 0.048, 0, 1)
    centre = 0.0185 + 0.0065 * np.sin(np.pi * np.clip(u * 0.95, 0, 1)) + 0.002 * (1 - u)
    half = 0.0026 * (1 - u) + 0.0012 * u
    return centre, half


def _brow_mask(x, y):
    ax = np.abs(x)
    centre, half = _brow_line(ax)
    inside = (ax > 0.010) & (ax < 0.062)
    return inside * smoothstep((half - np.abs(y - centre)) / 0.0025 + 0.5) \
        * smoothstep((ax - 0.010) / 0.004) * smoothstep((0.062 - ax) / 0.006)


def _hairline(alpha):
    a = np.abs(alpha)
    return np.interp(a, [0, 0.45, 0.85, 1.2, 1.45, 1.75, 2.3, np.pi],
                     [0.072, 0.068, 0.052, 0.030, 0.020, 0.030, -0.030, -0.070])


# ---- the parts --------------------------------------------------------------------------------------
def _grid_faces(rows, cols, wrap):
    """Quad-split faces of a rows x cols vertex grid, counter-clockwise seen from outside."""
    i, j = np.meshgrid(np.arange(rows - 1), np.arange(cols if wrap else cols - 1), indexing="ij")
    a = i * cols + j
    b = i * cols + (j + 1) % cols
    c = (i + 1) * cols + j
    d = (i + 1) * cols + (j + 1) % cols
    return np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])


def _skin(rows=100, cols=88):
    ys = _inverse_cdf(0.126, -0.300, rows, lambda y: (
        0.8 + 3.2 * ((y < 0.040) & (y > -0.135)) + 1.8 * ((y < -0.055) & (y > -0.092))
        + 1.8 * ((y < 0.032) & (y > 0.006)) - 0.5 * (y < -0.19)))
    # shift the rows near the mouth so that one lies exactly on the mouth line, without a kink
    i_m = int(np.argmin(np.abs(ys - MOUTH_Y)))
    ys = ys + (MOUTH_Y - ys[i_m]) * np.clip(1 - np.abs(np.arange(rows) - i_m) / 4, 0, 1)
    half = _inverse_cdf(0, np.pi, cols // 2 + 1, lambda a: 0.8 + 2.6 * (a < 1.15) + 0.6 * (a < 0.5))
    alphas = np.concatenate([half, -half[-2:0:-1]])  # 0 .. pi, then back round through negative angles
    Y, A = np.meshgrid(ys, alphas, indexing="ij")
    X, Z = _section(Y, A)
    front = smoothstep((np.cos(A) - 0.2) / 0.5)
    Z = Z + front * _front_relief(X, Y)
    # a softer edge on the sides, where the columns are sparse
    hair = smoothstep((Y - _hairline(A)) / (0.008 + 0.014 * np.abs(np.sin(A))))
    hair_volume = (0.007 + 0.006 * smoothstep((Y - 0.06) / 0.05)) * hair * smoothstep((Y - _hairline(A)) / 0.02)
    normal = np.stack([np.sin(A), np.zeros_like(A), np.cos(A)], -1)
    V = np.stack([X, Y, Z], -1) + hair_volume[..., None] * normal
    cols = len(alphas)
    V = V.reshape(-1, 3)
    faces = _grid_faces(rows, cols, wrap=True)
    # crown: one pole vertex closes the top ring
    pole = len(V)
    V = np.vstack([V, [[0.0, 0.131, -0.004]]])
    ring = np.arange(cols)
    faces = np.vstack([faces, np.stack([np.full(cols, pole), ring, (ring + 1) % cols], -1)])
    Y = V[:, 1]
    Xv = V[:, 0]
    hair_v = np.append(hair.ravel(), 1.0)
    front_v = np.append(front.ravel(), 0.0)
    lip = _lip_colour_mask(Xv, Y) * front_v
    brow = _brow_mask(Xv, Y) * front_v * (1 - hair_v)
    cloth = smoothstep((-0.180 - Y) / 0.01)
    colour = np.tile(SKIN_RGB, (len(V), 1))
    # a little warmth on the cheeks
    blush = 0.05 * _gauss((np.abs(Xv) - 0.045) / 0.015) * _gauss((Y + 0.03) / 0.015) * front_v
    colour = colour * (1 - blush[:, None]) + blush[:, None] * np.array([0.85, 0.45, 0.45])
    for mask, rgb in ((lip, LIP_RGB), (brow, BROW_RGB), (hair_v, HAIR_RGB), (cloth, CLOTH_RGB)):
        colour = colour * (1 - mask[:, None]) + mask[:, None] * np.array(rgb)
    material = np.full(len(V), M_SKIN, np.int8)
    material[lip > 0.5] = M_LIP
    material[brow > 0.5] = M_BROW
    material[hair_v > 0.5] = M_HAIR
    material[cloth > 0.5] = M_CLOTH

    # the mouth: duplicate the mouth-line vertices between the corners, for the lower lip
    i_m = int(np.argmin(np.abs(ys - MOUTH_Y)))
    row_x = V[i_m * cols:(i_m + 1) * cols, 0]
    row_front = np.cos(alphas) > 0
    inside = row_front & (np.abs(row_x) < MOUTH_HALF)
    split = i_m * cols + np.nonzero(inside)[0]
    lower_copy = np.arange(len(V), len(V) + len(split))
    remap = np.arange(len(V))
    remap[split] = lower_copy
    below = np.any((faces // cols > i_m) & (faces < pole), axis=1)  # faces reaching below the mouth row
    faces[below] = remap[faces[below]]
    V = np.vstack([V, V[split]])
    colour = np.vstack([colour, colour[split]])
    material = np.concatenate([material, material[split]])
    is_lower = np.zeros(len(V), bool)
    is_lower[lower_copy] = True
    # the corners are the first shared (not split) vertices either side
    outside = row_front & ~inside
    corners = i_m * cols + np.array([np.argmin(np.where(outside & (row_x > 0), row_x, 9)),
                                     np.argmin(np.where(outside & (row_x < 0), -row_x, 9))])
    return dict(V=V, F=faces, colour=colour, material=material, is_lower=is_lower,
                mouth_row=split, mouth_lower=lower_copy, mouth_corners=corners,
                front=np.concatenate([front_v, front_v[split]]))


def _uv_sphere(rows, cols):
    """Unit sphere with its poles on +-z: (vertices, faces, polar angle from +z)."""
    theta = np.linspace(0, np.pi, rows)[1:-1]
    phi = np.linspace(0, 2 * np.pi, cols, endpoint=False)
    T, P = np.meshgrid(theta, phi, indexing="ij")
    V = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    F = _grid_faces(rows - 2, cols, wrap=True)
    n = len(V)
    V = np.vstack([V, [[0, 0, 1], [0, 0, -1]]])
    ring = np.arange(cols)
    last = (rows - 3) * cols
    F = np.vstack([F, np.stack([np.full(cols, n), ring, (ring + 1) % cols], -1),
                   np.stack([np.full(cols, n + 1), last + (ring + 1) % cols, last + ring], -1)])
    polar = np.append(T.ravel(), [0.0, np.pi])
    return V, F, polar


def _eyeball(centre):
    V, F, polar = _uv_sphere(26, 40)
    colour = np.tile((0.93, 0.91, 0.88), (len(V), 1))
    iris = smoothstep((0.58 - polar) / 0.03)
    pupil = smoothstep((0.22 - polar) / 0.02)
    ring = smoothstep((polar - 0.46) / 0.1) * iris
    iris_rgb = np.array([0.30, 0.19, 0.11]) * (1 - 0.5 * ring[:, None])
    colour = colour * (1 - iris[:, None]) + iris[:, None] * iris_rgb
    colour = colour * (1 - pupil[:, None]) + pupil[:, None] * np.array([0.03, 0.03, 0.03])
    return centre + EYE_RADIUS * V, F, colour


def lid_elevation(az, mid):
    """Elevation (rad) of an eyelid's edge at azimuths ``az`` when its middle is at ``mid``."""
    shape = np.cos(np.clip(az / LID_CORNER_AZ, -1, 1) * np.pi / 2) ** 0.9
    return LID_CORNER + (mid - LID_CORNER) * shape


def lid_points(centre, az, s, mid, upper):
    """Positions of an eyelid shell's vertices (parameters ``az``, ``s`` in [0, 1] from the edge)."""
    edge = lid_elevation(az, mid)
    el = edge + s * LID_SPAN * (1 if upper else -1)
    r = EYE_RADIUS + (LID_GAP if upper else 0.6 * LID_GAP)  # the upper lid passes in front when they meet
    return centre + r * np.stack([np.cos(el) * np.sin(az), np.sin(el), np.cos(el) * np.cos(az)], -1)


def _lid(centre, upper):
    az = np.radians(np.linspace(-84, 84, 29))
    s = np.concatenate([np.linspace(0, 0.08, 4), np.linspace(0.12, 1, 9)])
    AZ, S = np.meshgrid(az, s, indexing="ij")
    V = lid_points(centre, AZ.ravel(), S.ravel(), LID_OPEN["upper" if upper else "lower"], upper)
    F = _grid_faces(len(az), len(s), wrap=False)
    if not upper:
        F = F[:, ::-1]
    colour = np.tile(SKIN_RGB, (len(V), 1)) * 0.97
    lash = smoothstep((0.07 - S.ravel()) / 0.05) * (0.85 if upper else 0.35)
    colour = colour * (1 - lash[:, None]) + lash[:, None] * np.array([0.10, 0.07, 0.06])
    return V, F, colour, AZ.ravel(), S.ravel()


def _teeth(z_front, upper):
    """A curved band of teeth behind the lips, the incisal edge at the mouth line."""
    ang = np.linspace(-1.0, 1.0, 25)
    r = 0.028
    hs = np.linspace(0, 1, 5)
    A, H = np.meshgrid(ang, hs, indexing="ij")
    top = MOUTH_Y + (0.009 if upper else -0.0015)
    bottom = MOUTH_Y + (0.0015 if upper else -0.008)
    y = top + (bottom - top) * H
    x = r * np.sin(A)
    z = z_front - 0.006 - r * (1 - np.cos(A))
    V = np.stack([x, y, z], -1).reshape(-1, 3)
    F = _grid_faces(len(ang), len(hs), wrap=False)[:, ::-1]
    shade = 0.92 - 0.25 * np.abs(A.ravel())  # teeth further round are in shadow
    colour = np.outer(shade, (0.95, 0.93, 0.86))
    return V, F, colour


def _ear(sx):
    """A flattened, tilted ellipsoid half sunk into the side of the head."""
    V, F, _ = _uv_sphere(16, 24)
    V = V[:, [2, 0, 1]] * np.array([0.0065, 0.031, 0.019])  # poles on +-x
    tilt, flare = np.radians(-12.0), np.radians(22.0 * sx)
    rx = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    ry = np.array([[np.cos(flare), 0, np.sin(flare)], [0, 1, 0], [-np.sin(flare), 0, np.cos(flare)]])
    V = V @ (ry @ rx).T
    a = float(_profile(np.array(-0.018))[0])
    V = V * np.array([sx, 1, 1]) + np.array([sx * (a - 0.002), -0.018, -0.016])
    F = F[:, [0, 2, 1]] if sx < 0 else F  # mirroring flips the winding
    # the poles moved from z to x by a cyclic permutation of axes, which keeps the winding
    colour = np.tile(SKIN_RGB, (len(V), 1)) * np.array([1.0, 0.95, 0.95])
    return V, F, colour


def _cavity(z_front):
    V, F, _ = _uv_sphere(14, 24)
    V = V * np.array([0.024, 0.016, 0.030]) + np.array([0.0, MOUTH_Y - 0.004, z_front - 0.034])
    colour = np.tile((0.22, 0.06, 0.06), (len(V), 1))
    return V, F[:, ::-1], colour  # seen from inside


@dataclass
class Head:
    """The neutral avatar.

    vertices (N, 3) metres; faces (F, 3); colour (N, 3) sRGB albedo; material (N,) M_* codes;
    part (N,) SKIN/EYEBALL/LID/TEETH/CAVITY; fp: feature point name -> vertex index;
    jaw_weight, head_weight, lower_lip (N,) in [0, 1]; lids: name -> (indices, az, s, centre, upper);
    eyes: "l"/"r" -> (indices, centre).
    """

    vertices: np.ndarray
    faces: np.ndarray
    colour: np.ndarray
    material: np.ndarray
    part: np.ndarray
    fp: dict
    jaw_weight: np.ndarray
    head_weight: np.ndarray
    lower_lip: np.ndarray
    lids: dict = field(default_factory=dict)
    eyes: dict = field(default_factory=dict)
    jaw_pivot: np.ndarray = field(default_factory=lambda: JAW_PIVOT.copy())

    def fp_positions(self, vertices=None):
        v = self.vertices if vertices is None else vertices
        return {name: v[i] for name, i in self.fp.items()}


def _nearest(V, candidates, target):
    idx = np.asarray(candidates)
    return int(idx[np.argmin(np.linalg.norm(V[idx] - np.asarray(target), axis=1))])


@functools.lru_cache(maxsize=1)
def build_head():
    """The avatar (cached: it is the same for every video)."""
    skin = _skin()
    V, F, C, M = skin["V"], skin["F"], skin["colour"], skin["material"]
    part = np.zeros(len(V), np.int8)
    pieces = [(V, F, C, M, part)]
    n = len(V)
    lids, eyes = {}, {}
    mouth_front_z = float(V[skin["mouth_row"], 2].max())

    def add(Vp, Fp, Cp, material, part_code):
        nonlocal n
        pieces.append((Vp, Fp + n, Cp, np.full(len(Vp), material, np.int8), np.full(len(Vp), part_code, np.int8)))
        idx = np.arange(n, n + len(Vp))
        n += len(Vp)
        return idx

    for side, sx in (("l", 1), ("r", -1)):
        base_z = _section(np.array(0.0), np.array(np.arcsin(np.clip(sx * EYE_X / 0.076, -1, 1))))[1]
        centre = np.array([sx * EYE_X, 0.0, float(base_z) - 0.0025 - EYE_RADIUS])
        Ve, Fe, Ce = _eyeball(centre)
        eyes[side] = (add(Ve, Fe, Ce, M_EYE, EYEBALL), centre)
        for upper in (True, False):
            Vl, Fl, Cl, az, s = _lid(centre, upper)
            lids[("upper_" if upper else "lower_") + side] = (add(Vl, Fl, Cl, M_SKIN, LID), az, s, centre, upper)
    for sx in (1, -1):
        add(*_ear(sx), M_SKIN, SKIN)
    add(*_teeth(mouth_front_z, True), M_TEETH, TEETH)
    low_idx = add(*_teeth(mouth_front_z, False), M_TEETH, TEETH)
    add(*_cavity(mouth_front_z), M_CAVITY, CAVITY)

    vertices = np.vstack([p[0] for p in pieces])
    faces = np.vstack([p[1] for p in pieces]).astype(np.int32)
    colour = np.vstack([p[2] for p in pieces])
    material = np.concatenate([p[3] for p in pieces])
    part = np.concatenate([p[4] for p in pieces])

    _carve_sockets(vertices, part, eyes)

    # lower-lip membership and the jaw's weights
    is_lower = np.zeros(len(vertices), bool)
    is_lower[:len(skin["is_lower"])] = skin["is_lower"]
    x, y, z = vertices.T
    below = (y < MOUTH_Y) | is_lower
    reach = MOUTH_HALF + 1.6 * np.clip(MOUTH_Y - y, 0, None)
    lower_lip = below * smoothstep((reach - np.abs(x)) / 0.006) * (part == SKIN)
    jaw = below * smoothstep((reach - np.abs(x)) / 0.014) * smoothstep((z - _NECK_Z) / 0.025)
    jaw = np.where(part == SKIN, jaw, 0.0)
    jaw[low_idx] = 1.0
    head_w = np.where(part == SKIN, smoothstep((y + 0.195) / 0.065), 1.0)

    fp = _feature_points(vertices, part, skin, lids, eyes)
    return Head(vertices=vertices, faces=faces, colour=colour, material=material, part=part, fp=fp,
                jaw_weight=jaw, head_weight=head_w, lower_lip=lower_lip, lids=lids, eyes=eyes)


def _carve_sockets(vertices, part, eyes):
    """Open the skin in an almond round each eye, just behind the eyelids and eyeball.

    Outside the almond the skin stays in front of the eyelid shells, so only the opening (and the
    lids when they close) shows; the polynomial smooth minimum blends the cut into the face.
    """
    skin = np.nonzero(part == SKIN)[0]
    R = EYE_RADIUS + LID_GAP
    for _, centre in eyes.values():
        d = vertices[skin, :2] - centre[:2]
        r = np.hypot(d[:, 0], d[:, 1])
        almond = np.hypot(d[:, 0] / (0.97 * R), d[:, 1] / (0.62 * R))
        socket = (centre[2] + np.sqrt(np.clip(R * R - r * r, 0, None)) - 0.0008
                  + 0.08 * smoothstep((almond - 1) / 0.8))
        z = vertices[skin, 2]
        k = 0.003  # polynomial smooth minimum
        h = np.clip(0.5 + 0.5 * (socket - z) / k, 0, 1)
        smin = socket * (1 - h) + z * h - k * h * (1 - h)
        near = (r < 0.05) & (z > centre[2] - 0.02)
        vertices[skin[near], 2] = smin[near]


def _feature_points(V, part, skin, lids, eyes):
    fp = {}
    skin_idx = np.nonzero(part == SKIN)[0]
    loft = np.arange(len(skin["front"]))
    front_skin = loft[skin["front"] > 0.9]
    upper_row, lower_row = skin["mouth_row"], skin["mouth_lower"]
    cl, cr = skin["mouth_corners"]
    fp["2.4"], fp["2.5"] = int(cl), int(cr)
    xq = V[cl, 0] / 2
    for name, row, x in (("2.2", upper_row, 0), ("2.6", upper_row, xq), ("2.7", upper_row, -xq),
                         ("2.3", lower_row, 0), ("2.8", lower_row, xq), ("2.9", lower_row, -xq)):
        fp[name] = _nearest(V, row, (x, MOUTH_Y, V[row, 2].max()))
    not_lower = np.setdiff1d(front_skin, lower_row)
    for name, x, y in (("8.1", 0, MOUTH_Y + 0.0078), ("8.5", xq, MOUTH_Y + 0.0068), ("8.6", -xq, MOUTH_Y + 0.0068),
                       ("8.3", V[cl, 0] + 0.003, MOUTH_Y), ("8.4", V[cr, 0] - 0.003, MOUTH_Y),
                       ("9.3", 0, -0.036), ("9.1", 0.016, -0.043), ("9.2", -0.016, -0.043), ("9.15", 0, -0.050),
                       ("5.3", 0.046, -0.022), ("5.4", -0.046, -0.022), ("5.1", 0.048, -0.060),
                       ("5.2", -0.048, -0.060)):
        fp[name] = _nearest(V[:, :2], not_lower, (x, y))
    for name, x, y in (("8.2", 0, MOUTH_Y - 0.0105), ("8.7", xq, MOUTH_Y - 0.009), ("8.8", -xq, MOUTH_Y - 0.009),
                       ("2.10", 0, -0.092), ("2.1", 0, -0.116)):
        cand = front_skin[(V[front_skin, 1] < MOUTH_Y - 0.002)]
        fp[name] = _nearest(V[:, :2], cand, (x, y))
    for side, sx, inner, mid, outer in (("l", 1, "4.1", "4.3", "4.5"), ("r", -1, "4.2", "4.4", "4.6")):
        for name, ax in ((inner, 0.016), (mid, 0.034), (outer, 0.052)):
            fp[name] = _nearest(V[:, :2], front_skin, (sx * ax, _brow_line(np.array(ax))[0]))
    # ears: top and back of each ear
    for name, sx, y, z in (("10.1", 1, 0.008, -0.012), ("10.2", -1, 0.008, -0.012),
                           ("10.3", 1, -0.020, -0.029), ("10.4", -1, -0.020, -0.029)):
        fp[name] = _nearest(V, skin_idx, (sx * 0.09, y, z))
    for name, key in (("3.1", "upper_l"), ("3.2", "upper_r"), ("3.3", "lower_l"), ("3.4", "lower_r")):
        idx, az, s, _, _ = lids[key]
        fp[name] = int(idx[np.argmin(np.abs(az) + s)])
    for name, side in (("3.5", "l"), ("3.6", "r")):
        idx, centre = eyes[side]
        fp[name] = int(idx[np.argmax(V[idx, 2])])
    # 7.1 is a pivot inside the neck: no surface vertex, kept as a position by the deformer
    return fp
