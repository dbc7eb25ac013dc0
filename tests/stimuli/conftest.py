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


def mp4_head(data):
    """The bytes of an MP4 before its first sample: ftyp, moov and the mdat box header."""
    pos = 0
    while data[pos + 4:pos + 8] != b"mdat":
        pos += int.from_bytes(data[pos:pos + 4], "big")
    return data[:pos + 8]


def ffmpeg(*args):
    subprocess.run(["ffmpeg", "-nostdin", "-v", "error", "-y", *map(str, args)], check=True)


# ffmpeg arguments for a short real file of each accepted format, from lavfi sources.
AUDIO_CODECS = {
    ".wav": ["-c:a", "pcm_s16le"], ".flac": ["-c:a", "flac"], ".mp3": ["-c:a", "libmp3lame"],
    ".ogg": ["-c:a", "libvorbis"], ".opus": ["-c:a", "libopus"], ".m4a": ["-c:a", "aac"],
    ".webm": ["-c:a", "libopus"],
}


def make_audio(path, seconds=1.0, frequency=440, *extra):
    """A sine tone in the format the suffix names (extra: further ffmpeg output options, e.g. tags)."""
    ffmpeg("-f", "lavfi", "-i", f"sine=frequency={frequency}:duration={seconds}", *AUDIO_CODECS[path.suffix],
           *extra, path)
    return path


def make_video(path, seconds=1.0, size="96x64", *extra):
    codecs = (["-c:v", "libvpx-vp9", "-pix_fmt", "yuv420p", "-c:a", "libopus"] if path.suffix == ".webm"
              else ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-c:a", "aac", "-movflags", "+faststart"])
    ffmpeg("-f", "lavfi", "-i", f"testsrc=size={size}:rate=10:duration={seconds}", "-f", "lavfi", "-i",
           f"sine=frequency=330:duration={seconds}", *codecs, "-shortest", *extra, path)
    return path


def make_speech(path, text, speed=175, voice="en"):
    """Real speech from espeak-ng (a 22.05 kHz 16-bit mono wav)."""
    subprocess.run(["espeak-ng", "-v", voice, "-s", str(speed), "-w", str(path), text], check=True)
    return path


def decoded(path, stream="a", sample_format="s16le"):
    """The decoded samples (audio, s16le unless told) or frames' md5s (video) ffmpeg gets from a file."""
    if stream == "a":
        return subprocess.run(["ffmpeg", "-v", "error", "-i", str(path), "-map", "0:a", "-f", sample_format, "-"],
                              check=True, capture_output=True).stdout
    frames = subprocess.run(["ffmpeg", "-v", "error", "-i", str(path), "-map", "0:v", "-f", "framemd5", "-"],
                          check=True, capture_output=True, text=True).stdout
    return [line.split(",")[-1] for line in frames.splitlines() if not line.startswith("#")]
