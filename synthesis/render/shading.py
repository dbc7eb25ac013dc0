"""Fixed lighting, computed per vertex in numpy (Gouraud shading).

Lighting the vertices here and drawing them unlit (pyrender's FLAT mode) keeps the fragment work of
a software rasteriser (llvmpipe) to a colour interpolation: about three times faster than pyrender's
physically based shader on the CPU, and the lights cannot drift between frames or machines.
Lights are fixed in the camera's frame: a warm key light from the upper left, a cool fill from the
right, a rim light from behind, and ambient light.
"""
import numpy as np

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
    M_EYE: (0.60, 90.0, 0.05),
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
        self.n = len(albedo)
        self.faces = np.asarray(faces)
        self._corner_vertex = self.faces.ravel()
        self.albedo = srgb_to_linear(albedo)
        spec, shine, emit = (np.array([_MATERIALS[int(m)][k] for m in material]) for k in range(3))
        self.spec, self.shine, self.emit = spec, shine, emit

    def normals(self, vertices):
        """(N, 3) unit vertex normals: the sum of the area-weighted normals of a vertex's faces."""
        v = vertices[self.faces]
        a, b = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
        fn = np.empty_like(a)
        fn[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
        fn[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
        fn[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        corner = np.repeat(fn, 3, axis=0)
        vn = np.stack([np.bincount(self._corner_vertex, corner[:, k], self.n) for k in range(3)], -1)
        return vn / np.maximum(np.sqrt(np.einsum("ij,ij->i", vn, vn))[:, None], 1e-12)

    def colours(self, vertices):
        """(N, 3) float32 sRGB in [0, 1]: lit colours of the deformed ``vertices`` (N, 3)."""
        n = self.normals(vertices)
        diffuse = np.tile(AMBIENT, (len(n), 1))
        specular = np.zeros(len(n))
        for direction, rgb in LIGHTS:
            lam = np.clip(n @ direction, 0, None)
            # wrap-around diffuse softens the terminator, as light scattered under skin does
            diffuse += np.outer(0.75 * lam + 0.25 * np.clip((n @ direction + 0.4) / 1.4, 0, None), rgb)
            half = _unit(direction + VIEW)
            specular += rgb.mean() * np.clip(n @ half, 0, None) ** self.shine * (lam > 0)
        lit = self.albedo * diffuse + (self.spec * specular + self.emit)[:, None]
        return _SRGB_LUT[(np.clip(lit, 0, 1) * (_LUT_SIZE - 1) + 0.5).astype(np.intp)]
