"""Fixed lighting, computed per vertex in numpy (Gouraud shading).

Lighting the vertices here and drawing them unlit (pyrender's FLAT mode) keeps the fragment work of
a software rasteriser (llvmpipe) to a colour interpolation: about three times faster than pyrender's
physically based shader on the CPU, and the lights cannot drift between frames or machines.
Lights are fixed in the camera's frame: a warm key light from the upper left, a cool fill from the
right, a rim light from behind, and ambient light.
"""
import numpy as np
from scipy import sparse

from .head import (M_BROW, M_CAVITY, M_CLOTH, M_EYE, M_HAIR, M_LIP, M_SKIN, M_TEETH)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


LIGHTS = [  # (direction towards the light, linear RGB intensity)
    (_unit([-0.55, 0.55, 0.75]), np.array([1.05, 0.98, 0.90])),
    (_unit([0.70, 0.10, 0.55]), np.array([0.32, 0.36, 0.42])),
    (_unit([0.20, 0.60, -0.80]), np.array([0.25, 0.25, 0.28])),
]
AMBIENT = np.array([0.20, 0.20, 0.22])
VIEW = np.array([0.0, 0.0, 1.0])  # the camera looks along -z from far away

#            specular  shininess  ambient occlusion-free emission
_MATERIALS = {
    M_SKIN: (0.10, 18.0, 0.0),
    M_LIP: (0.22, 30.0, 0.0),
    M_HAIR: (0.12, 12.0, 0.0),
    M_BROW: (0.04, 10.0, 0.0),
    M_EYE: (0.30, 90.0, 0.03),
    M_TEETH: (0.25, 40.0, 0.0),
    M_CAVITY: (0.0, 1.0, 0.0),
    M_CLOTH: (0.04, 8.0, 0.0),
}


def srgb_to_linear(c):
    c = np.asarray(c, float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    c = np.clip(c, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


_LUT_SIZE = 4096
_SRGB_LUT = linear_to_srgb(np.linspace(0, 1, _LUT_SIZE)).astype(np.float32)


class Shader:
    """Per-vertex normals and colours for a fixed topology.

    ``faces`` (F, 3), ``albedo`` (N, 3) sRGB, ``material`` (N,) M_* codes.
    """

    def __init__(self, faces, albedo, material):
        n, faces = len(albedo), np.asarray(faces)
        self._corners = [np.ascontiguousarray(faces[:, k]) for k in range(3)]
        # vertex normal = the sum of its faces' area-weighted normals: one sparse product
        self._incidence = sparse.csr_matrix(
            (np.ones(faces.size, np.float32), (faces.ravel(), np.repeat(np.arange(len(faces)), 3))),
            shape=(n, len(faces)))
        self.albedo = srgb_to_linear(albedo).astype(np.float32)
        spec, shine, emit = (np.array([_MATERIALS[int(m)][k] for m in material], np.float32) for k in range(3))
        self.spec, self.shine, self.emit = spec, shine, emit
        self._lights = [(d.astype(np.float32), rgb.astype(np.float32), _unit(d + VIEW).astype(np.float32))
                        for d, rgb in LIGHTS]

    def normals(self, vertices):
        """(N, 3) float32 unit vertex normals of ``vertices`` (N, 3)."""
        x, y, z = np.asarray(vertices, np.float32).T.copy()
        f0, f1, f2 = self._corners
        ax, ay, az = x[f1] - x[f0], y[f1] - y[f0], z[f1] - z[f0]
        bx, by, bz = x[f2] - x[f0], y[f2] - y[f0], z[f2] - z[f0]
        face = np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=1)
        vn = self._incidence @ face
        return vn / np.maximum(np.sqrt(np.einsum("ij,ij->i", vn, vn)), 1e-12)[:, None]

    def colours(self, vertices):
        """(N, 3) float32 sRGB in [0, 1]: lit colours of the deformed ``vertices`` (N, 3)."""
        n = self.normals(vertices)
        diffuse = np.empty_like(n)
        diffuse[:] = AMBIENT
        specular = np.zeros(len(n), np.float32)
        for direction, rgb, half in self._lights:
            cos = n @ direction
            lam = np.maximum(cos, 0)
            # wrap-around diffuse softens the terminator, as light scattered under skin does
            diffuse += (0.75 * lam + 0.25 * np.maximum((cos + 0.4) / 1.4, 0))[:, None] * rgb
            specular += rgb.mean() * np.maximum(n @ half, 0) ** self.shine * (lam > 0)
        lit = self.albedo * diffuse
        lit += (self.spec * specular + self.emit)[:, None]
        return _SRGB_LUT[(np.clip(lit, 0, 1) * (_LUT_SIZE - 1) + 0.5).astype(np.intp)]
