"""Benchmark of the talking-head renderer (issue 4): frames per second of each stage and end to end.

Stages, each alone, at 640x480 and 1280x720:
  deform   FAPs -> vertices (RBF fields, jaw, eyelids, head rotation), numpy
  shade    vertex normals and fixed lights -> vertex colours, numpy
  render   pyrender/EGL draw + readback of the 24k-triangle avatar (llvmpipe here: the CPU),
           with 4x multisampling (the default) and without
  encode   ffmpeg libx264 (veryfast, crf 20) + AAC of frames already in memory
  end to end  render_video of one utterance: this process deforms, shades and draws while ffmpeg
           encodes in its own process; and two such videos at once in a 2-process spawn pool
           (how regenerate_stimuli uses both cores), reported as total frames per second.
Baselines measured in the same run: pyrender's own lit (physically based) shader drawing the same mesh
(the issue's reference figure was about 20 fps at 640x480 on one core with 4x MSAA), and ffmpeg
encoding the same number of frames of its own test pattern (lavfi testsrc), i.e. the encoder alone.
The animation is a synthetic FAP track (jaw, lips, brows, blinks, head motion), not IEMOCAP data.
The CPU is shared with other work, so wall-clock figures are noisy (each is the best of --repeats runs);
CPU time per frame is also reported, with the frame rate two idle cores could reach at that cost.
Usage: python bench/bench_render.py [--quick]
"""
import argparse
import multiprocessing
import resource
import subprocess
import tempfile
import time
import wave
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

SIZES = [(640, 480), (1280, 720)]


def synthetic_faps(n, fps=30, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fps
    f = np.zeros((n, 68))
    f[:, 2] = 300 * (1 + np.sin(2 * np.pi * 4 * t))                       # jaw
    f[:, [3, 50]] = 60 * np.sin(2 * np.pi * 3 * t)[:, None]                # upper lip
    f[:, [4, 51]] = -250 * (1 + np.sin(2 * np.pi * 4 * t))[:, None]        # lower lip with the jaw
    f[:, 30:36] = 120 * np.sin(2 * np.pi * 0.7 * t)[:, None]               # brows
    blink = (np.arange(n) % 90) < 5
    f[blink, 18:20] = 1024
    f[:, 47:50] = rng.normal(0, 1, 3) * 8000 * np.sin(2 * np.pi * 0.4 * t)[:, None]
    return f


def write_wav(path, seconds, sr=16000):
    x = (6000 * np.sin(2 * np.pi * 180 * np.arange(int(sr * seconds)) / sr)).astype(np.int16)
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(sr)
        w.writeframes(x.tobytes())


def best(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def cpu_ms(fn, n):
    """CPU milliseconds per frame of this process (all its threads: llvmpipe's too) and its children."""
    def total():
        me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime
    t0 = total()
    fn()
    return (total() - t0) / n * 1000


def stage_figures(n, repeats):
    from synthesis.render.render import _pipeline
    from synthesis.render.scene import frame_renderer
    from synthesis.render.video import VideoWriter

    deformer, shader = _pipeline()
    faps = synthetic_faps(n)
    verts = [deformer.vertices(row) for row in faps]
    cols = [shader.colours(v) for v in verts]
    out = {"deform": n / best(lambda: [deformer.vertices(row) for row in faps], repeats),
           "shade": n / best(lambda: [shader.colours(v) for v in verts], repeats)}
    cpu = {"deform": cpu_ms(lambda: [deformer.vertices(row) for row in faps], n),
           "shade": cpu_ms(lambda: [shader.colours(v) for v in verts], n)}
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "a.wav"
        write_wav(wav, n / 30)
        for size in SIZES:
            r = frame_renderer(deformer.head.faces, len(deformer.neutral), size)
            frames = [r.render(v, c) for v, c in zip(verts, cols)]
            out[f"render {size[0]}x{size[1]}"] = n / best(
                lambda: [r.render(v, c) for v, c in zip(verts, cols)], repeats)
            cpu[f"render {size[0]}x{size[1]}"] = cpu_ms(lambda: [r.render(v, c) for v, c in zip(verts, cols)], n)
            r = frame_renderer(deformer.head.faces, len(deformer.neutral), size, antialias=False)
            out[f"render {size[0]}x{size[1]}, no antialiasing"] = n / best(
                lambda: [r.render(v, c) for v, c in zip(verts, cols)], repeats)
            cpu[f"render {size[0]}x{size[1]}, no antialiasing"] = cpu_ms(
                lambda: [r.render(v, c) for v, c in zip(verts, cols)], n)
            r = frame_renderer(deformer.head.faces, len(deformer.neutral), size)

            def encode():
                with VideoWriter(Path(tmp) / "e.mp4", size, 30, wav) as w:
                    for fr in frames:
                        w.write(fr)
            out[f"encode {size[0]}x{size[1]}"] = n / best(encode, repeats)
            cpu[f"encode {size[0]}x{size[1]}"] = cpu_ms(encode, n)
            out[f"baseline ffmpeg testsrc {size[0]}x{size[1]}"] = n / best(
                lambda: _ffmpeg_testsrc(size, n, wav, Path(tmp) / "b.mp4"), repeats)
    # the baseline needs its own process: pyrender's EGL teardown ends every context of the process
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        for size in SIZES:
            out[f"baseline pyrender lit shader {size[0]}x{size[1]}"] = pool.submit(_lit_baseline, min(n, 20), size).result()
    return out, cpu


def _lit_baseline(n, size):
    """fps of draw + read back with pyrender's PBR shader, one light, 4x MSAA; a new mesh per frame."""
    import trimesh

    from synthesis.render.gl import pyrender
    from synthesis.render.render import _pipeline

    deformer, _ = _pipeline()
    verts = [deformer.vertices(row) for row in synthetic_faps(n)]
    scene = pyrender.Scene(bg_color=[0.3, 0.33, 0.38, 1], ambient_light=[0.2] * 3)
    pose = np.eye(4)
    pose[:3, 3] = [0, -0.035, 0.8]
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(25)), pose=pose)
    scene.add(pyrender.DirectionalLight(intensity=3.0), pose=pose)
    renderer = pyrender.OffscreenRenderer(*size)
    node = None
    t0 = time.perf_counter()
    for v in verts:
        if node is not None:
            scene.remove_node(node)
        mesh = pyrender.Mesh.from_trimesh(trimesh.Trimesh(v, deformer.head.faces, process=False))
        node = scene.add(mesh)
        renderer.render(scene)
    return n / (time.perf_counter() - t0)


def _ffmpeg_testsrc(size, n, wav, out):
    subprocess.run(["ffmpeg", "-v", "error", "-y", "-f", "lavfi", "-i", f"testsrc=s={size[0]}x{size[1]}:r=30",
                    "-i", str(wav), "-frames:v", str(n), "-c:v", "libx264", "-preset", "veryfast", "-crf", "20",
                    "-profile:v", "high", "-pix_fmt", "yuv420p", "-c:a", "aac", str(out)], check=True)


def one_video(n, size, seed, antialias=True):
    """Render one synthetic utterance of n frames end to end; returns seconds."""
    from synthesis.render import render_video

    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "a.wav"
        write_wav(wav, n / 30)
        t0 = time.perf_counter()
        render_video(synthetic_faps(n, seed=seed), 30, wav, Path(tmp) / "v.mp4", size=size, antialias=antialias)
        return time.perf_counter() - t0


def end_to_end(n, repeats):
    out = {}
    for size in SIZES:
        one_video(10, size, 0)  # warm: the head, the fields and the GL context are made once per process
        out[f"end to end, 1 video {size[0]}x{size[1]}"] = n / min(one_video(n, size, 0) for _ in range(repeats))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        for size in SIZES:
            list(pool.map(one_video, [10, 10], [size] * 2, [0, 1]))
            t0 = time.perf_counter()
            list(pool.map(one_video, [n, n], [size] * 2, [0, 1]))
            out[f"end to end, 2 videos at once {size[0]}x{size[1]}"] = 2 * n / (time.perf_counter() - t0)
        list(pool.map(one_video, [10, 10], [SIZES[0]] * 2, [0, 1], [False] * 2))
        t0 = time.perf_counter()
        list(pool.map(one_video, [n, n], [SIZES[0]] * 2, [0, 1], [False] * 2))
        out["end to end, 2 videos at once 640x480, no antialiasing"] = 2 * n / (time.perf_counter() - t0)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames and repeats")
    args = parser.parse_args(argv)
    n, repeats = (30, 1) if args.quick else (60, 2)
    figures, cpu = stage_figures(n, repeats)
    figures.update(end_to_end(n, repeats))
    print(f"talking-head renderer, {n} frames of synthetic FAPs, frames per second (best of {repeats}; shared CPU)")
    for name, fps in figures.items():
        print(f"  {name:48s} {fps:8.1f}")
    for w, h in SIZES:
        print(f"  ratio render / pyrender lit baseline {w}x{h}:  "
              f"{figures[f'render {w}x{h}'] / figures[f'baseline pyrender lit shader {w}x{h}']:.2f}")
        print(f"  ratio encode / ffmpeg testsrc baseline {w}x{h}: "
              f"{figures[f'encode {w}x{h}'] / figures[f'baseline ffmpeg testsrc {w}x{h}']:.2f}")
    print("CPU milliseconds per frame (all threads and ffmpeg; less sensitive to other load than wall time)")
    for name, ms in cpu.items():
        print(f"  {name:48s} {ms:8.1f}")
    for w, h in SIZES:
        for aa in ("", ", no antialiasing"):
            per_frame = cpu["deform"] + cpu["shade"] + cpu[f"render {w}x{h}{aa}"] + cpu[f"encode {w}x{h}"]
            print(f"  all stages {w}x{h}{aa}: {per_frame:.1f} ms, so at most {2000 / per_frame:.0f} fps on 2 idle cores")
    print("  target: end to end >= 30 fps at 640x480 using both cores")


if __name__ == "__main__":
    main()
