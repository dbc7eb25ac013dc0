"""Encoding: raw RGB frames piped to ffmpeg (through ffmpeg-python), muxed with the utterance's wav.

H.264 High profile, yuv420p, AAC, ``+faststart`` so browsers can play while downloading.
Metadata is stripped (``-map_metadata -1``, an empty title, bit-exact muxing: the only tags left
are the container brand, handler names and the generic "Lavc libx264" encoder tag): nothing inside
a stimulus file may reveal its condition or model.
"""
import json
import subprocess
import wave

import ffmpeg
import numpy as np


def wav_duration(path):
    """Seconds of audio in a PCM wav file."""
    try:
        with wave.open(str(path), "rb") as w:
            return w.getnframes() / float(w.getframerate())
    except (wave.Error, EOFError) as exc:
        raise ValueError(f"{path}: not a readable PCM wav file ({exc})") from None


class VideoWriter:
    """Context manager: ``write(frame (H, W, 3) uint8)`` each frame; the mp4 is complete on exit."""

    def __init__(self, out_path, size, fps, wav_path, crf=20, preset="veryfast"):
        self.out_path, self.size = str(out_path), tuple(size)
        video = ffmpeg.input("pipe:", format="rawvideo", pix_fmt="rgb24", s=f"{size[0]}x{size[1]}",
                             framerate=fps)
        audio = ffmpeg.input(str(wav_path)).audio
        stream = ffmpeg.output(
            video, audio, self.out_path, format="mp4",
            vcodec="libx264", pix_fmt="yuv420p", crf=crf, preset=preset, acodec="aac", audio_bitrate="128k",
            movflags="+faststart", map_metadata=-1, map_chapters=-1, **{
                # No B-frames and no scene-cut key frames: every condition's video gets the same frame
                # types, so stimuli.mp4_samples can give an item's files one sample table.
                "bf": 0, "sc_threshold": 0,
                "profile:v": "high", "metadata": "title=", "fflags": "+bitexact",
                "flags:v": "+bitexact", "flags:a": "+bitexact"})
        self._stream = stream.global_args("-hide_banner", "-loglevel", "error", "-nostdin").overwrite_output()
        self._process = None

    def __enter__(self):
        self._process = self._stream.run_async(pipe_stdin=True, pipe_stderr=True)
        return self

    def write(self, frame):
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if frame.shape != (self.size[1], self.size[0], 3):
            raise ValueError(f"frame shape {frame.shape} does not match the video size {self.size}")
        self._process.stdin.write(frame.tobytes())

    def __exit__(self, exc_type, exc, tb):
        self._process.stdin.close()
        err = self._process.stderr.read().decode(errors="replace")
        code = self._process.wait()
        if exc_type is None and code != 0:
            raise RuntimeError(f"ffmpeg failed writing {self.out_path}: {err.strip()}")
        return False


def probe(path):
    """ffprobe's JSON (format and streams, with their tags) for a media file."""
    out = subprocess.run(["ffprobe", "-v", "error", "-print_format", "json", "-show_format", "-show_streams",
                          "-count_frames", str(path)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)
