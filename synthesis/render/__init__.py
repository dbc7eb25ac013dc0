"""Talking-head rendering: MPEG-4 FAPs (+ the utterance's wav) -> an H.264/AAC mp4, and .fap export.

``render_video(faps (T, 68), fps, wav_path, out_path, size=(640, 480), video_fps=30)``;
``write_fap_file(path, faps (T, 68), mask (T, 68), fps, name)``.
"""
from .fapfile import read_fap_file, write_fap_file
from .render import render_frames, render_video, resample_faps

__all__ = ["render_video", "render_frames", "resample_faps", "write_fap_file", "read_fap_file"]
