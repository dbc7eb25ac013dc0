import subprocess

import pytest


def make_mp4(path, seconds=1):
    """A small real H.264/AAC mp4: ffmpeg's test pattern and a sine tone."""
    subprocess.run(
        ["ffmpeg", "-v", "error", "-y", "-f", "lavfi", "-i", f"testsrc=size=160x120:rate=10:duration={seconds}",
         "-f", "lavfi", "-i", f"sine=frequency=440:duration={seconds}", "-c:v", "libx264", "-pix_fmt", "yuv420p",
         "-c:a", "aac", "-shortest", "-movflags", "+faststart", str(path)],
        check=True,
    )
    return path


@pytest.fixture(scope="session")
def small_mp4(tmp_path_factory):
    return make_mp4(tmp_path_factory.mktemp("mp4") / "clip.mp4")
