"""Offscreen drawing of the avatar with pyrender: a fixed camera, one mesh, one renderer per process.

The mesh's topology never changes, so each frame only its vertex buffer (positions and lit colours,
see ``shading``) is rewritten in place; the scene, camera and GL context are made once per process
(EGL contexts cannot cross a fork, hence the spawn pools of ``synthesis.parallel``).
"""
import numpy as np

from .gl import GL, pyrender

CAMERA_POSITION = np.array([0.0, -0.035, 0.80])
CAMERA_YFOV = np.radians(25.0)
BACKGROUND = (0.30, 0.33, 0.38)

_RENDERER = None  # the process's one renderer, made on first use


def check_size(size):
    """(width, height) as ints; both must be even (yuv420p halves them) and positive."""
    width, height = (int(v) for v in size)
    if width <= 0 or height <= 0 or width % 2 or height % 2:
        raise ValueError(f"size must be two positive even numbers (width, height), got {size!r}")
    return width, height


class FrameRenderer:
    """Draws (N, 3) vertices with (N, 3) sRGB colours over the faces given at construction."""

    def __init__(self, faces, n_vertices, size, antialias=True):
        width, height = check_size(size)
        self.n = n_vertices
        self.antialias = antialias
        self._samples_set_for = None  # (width, height) whose framebuffer has our sample count
        self._scene = pyrender.Scene(bg_color=[*BACKGROUND, 1.0], ambient_light=[0.0, 0.0, 0.0])
        material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[1.0, 1.0, 1.0, 1.0], doubleSided=False)
        self._primitive = pyrender.Primitive(
            positions=np.zeros((n_vertices, 3), np.float32),
            color_0=np.ones((n_vertices, 4), np.float32),
            indices=np.asarray(faces, np.uint32), material=material, mode=pyrender.GLTF.TRIANGLES)
        self._scene.add(pyrender.Mesh([self._primitive]))
        pose = np.eye(4)
        pose[:3, 3] = CAMERA_POSITION
        self._scene.add(pyrender.PerspectiveCamera(yfov=CAMERA_YFOV, znear=0.3, zfar=1.5), pose=pose)
        self._renderer = pyrender.OffscreenRenderer(width, height)
        # colour only: pyrender would also read back and linearise the depth buffer, unused here
        self._renderer._renderer._read_main_framebuffer = self._read_colour
        self._buffer = np.zeros((n_vertices, 7), np.float32)
        self._buffer[:, 6] = 1.0
        self._bound = False

    @property
    def size(self):
        return self._renderer.viewport_width, self._renderer.viewport_height

    def resize(self, size):
        width, height = check_size(size)
        self._renderer.viewport_width, self._renderer.viewport_height = width, height

    def _set_samples(self):
        """pyrender always multisamples 4x; without antialiasing, give its buffers one sample instead.

        llvmpipe's 4x MSAA about doubles the CPU time of a frame (see bench/bench_render.py).
        """
        if self.antialias or self._samples_set_for == self.size:
            return
        width, height = self.size
        gl_renderer = self._renderer._renderer
        gl_renderer.viewport_width, gl_renderer.viewport_height = width, height
        gl_renderer._configure_main_framebuffer()
        for buffer, fmt in ((gl_renderer._main_cb_ms, GL.GL_RGBA), (gl_renderer._main_db_ms, GL.GL_DEPTH_COMPONENT24)):
            GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, buffer)
            GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, 0, fmt, width, height)
        self._samples_set_for = self.size

    def _read_colour(self, scene, flags):
        width, height = self.size
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self._renderer._renderer._main_fb_ms)
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, self._renderer._renderer._main_fb)
        GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_COLOR_BUFFER_BIT, GL.GL_LINEAR)
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, self._renderer._renderer._main_fb)
        GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
        data = GL.glReadPixels(0, 0, width, height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE)
        return np.frombuffer(data, np.uint8).reshape(height, width, 3)[::-1], None

    def render(self, vertices, colours):
        """(H, W, 3) uint8 image of the mesh with these vertex positions and colours."""
        self._buffer[:, :3] = vertices
        self._buffer[:, 3:6] = colours
        if not self._bound:
            # the first draw uploads the primitive (pyrender builds its buffers from these arrays)
            self._primitive.positions = self._buffer[:, :3].copy()
            self._primitive.color_0 = self._buffer[:, 3:].copy()
            self._bound = True
        else:
            self._renderer._platform.make_current()
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self._primitive._buffers[0])
            GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, self._buffer.nbytes, self._buffer)
        self._renderer._platform.make_current()
        self._set_samples()
        colour, _ = self._renderer.render(self._scene, flags=pyrender.RenderFlags.FLAT)
        return colour


def frame_renderer(faces, n_vertices, size, antialias=True):
    """The process's renderer for this mesh, resized to ``size``; made lazily, once per process.

    ``antialias``: 4x multisampling (True) or none.
    """
    global _RENDERER
    if _RENDERER is None or _RENDERER.n != n_vertices:
        _RENDERER = FrameRenderer(faces, n_vertices, size, antialias)
    elif _RENDERER.size != check_size(size):
        _RENDERER.resize(size)
    if _RENDERER.antialias != antialias:
        _RENDERER._renderer._platform.make_current()
        _RENDERER.antialias = antialias
        _RENDERER._samples_set_for = None
        _RENDERER._renderer._renderer._delete_main_framebuffer()  # pyrender remakes it, 4x
    return _RENDERER
