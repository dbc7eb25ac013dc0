"""Media files a browser can play: probe, decode check, metadata strip and transcode, with ffprobe/ffmpeg.

Plain Python, no Django: the registration (stimuli.register) and the render workers both use it.
A file is accepted as it is when its container and codecs are ones every current browser plays
(MDN, "Media container formats" and "Web audio codec guide"):

| container | extensions | video | audio |
|---|---|---|---|
| mp4 | .mp4 .m4v .m4a | h264 (yuv420p), av1, vp9 | aac, mp3, opus, flac |
| webm | .webm | vp8, vp9, av1 | opus, vorbis |
| wav | .wav | - | pcm_u8, pcm_s16le, pcm_s24le, pcm_f32le |
| mp3 | .mp3 | - | mp3 |
| ogg | .ogg .oga .opus | - | opus, vorbis |
| flac | .flac | - | flac |

Anything else that decodes is re-encoded on request (``transcode``): video to H.264/AAC in MP4,
audio to PCM WAV (the decoded samples, so speech stimuli lose nothing). Compressed audio that browsers
play is stored as PCM WAV too unless the importer is told to keep it (SIZE_REVEALING_AUDIO).
"""
import json
import math
import subprocess
from dataclasses import dataclass
from pathlib import Path

# Words that must never appear in a file a rater receives (container or stream tags).
BLIND_WORDS = ("original", "no_eyebrow", "no_head", "separate", "only_head", "jdbn", "eyebrow", "condition")

CONTAINERS = {
    # name: (extensions, ffprobe format names, video codecs, audio codecs)
    "mp4": ((".mp4", ".m4v", ".m4a"), ("mov,mp4,m4a,3gp,3g2,mj2",), ("h264", "av1", "vp9"),
            ("aac", "mp3", "opus", "flac")),
    "webm": ((".webm",), ("matroska,webm",), ("vp8", "vp9", "av1"), ("opus", "vorbis")),
    "wav": ((".wav",), ("wav",), (), ("pcm_u8", "pcm_s16le", "pcm_s24le", "pcm_f32le")),
    "mp3": ((".mp3",), ("mp3",), (), ("mp3",)),
    "ogg": ((".ogg", ".oga", ".opus"), ("ogg",), (), ("opus", "vorbis")),
    "flac": ((".flac",), ("flac",), (), ("flac",)),
}
EXTENSIONS = {ext: name for name, (exts, *_) in CONTAINERS.items() for ext in exts}
# The extension a stored file gets, per (container, media kind).
STORED_EXTENSION = {("mp4", "video"): ".mp4", ("mp4", "audio"): ".m4a", ("webm", "video"): ".webm",
                    ("webm", "audio"): ".webm", ("wav", "audio"): ".wav", ("mp3", "audio"): ".mp3",
                    ("ogg", "audio"): ".ogg", ("flac", "audio"): ".flac"}
MIME_TYPES = {".mp4": "video/mp4", ".m4a": "audio/mp4", ".webm": "video/webm", ".wav": "audio/wav",
              ".mp3": "audio/mpeg", ".ogg": "audio/ogg", ".flac": "audio/flac"}
AUDIO_MIME_OVERRIDES = {".webm": "audio/webm"}
VIDEO_PIXEL_FORMATS = ("yuv420p", "yuvj420p")
MUXERS = {"mp4": "mp4", "webm": "webm", "wav": "wav", "mp3": "mp3", "ogg": "ogg", "flac": "flac"}
DECODE_SECONDS = 3  # enough to meet a broken stream, short enough for thousands of files


class MediaError(ValueError):
    """The file cannot be used as a stimulus; the message says why."""


@dataclass(frozen=True)
class MediaInfo:
    container: str | None  # a key of CONTAINERS, or None when the container is not one browsers play
    kind: str  # "audio" or "video"
    video_codec: str | None
    audio_codec: str | None
    duration: float
    problem: str  # why a browser would not play it as it is ("" when it would)
    tags: str = ""  # every container and stream tag, "key value" lowercased, for the blinding check

    @property
    def playable(self) -> bool:
        return not self.problem

    @property
    def extension(self) -> str:
        return STORED_EXTENSION[(self.container, self.kind)]


def mime_type(file_name: str, kind: str) -> str:
    suffix = Path(file_name).suffix.lower()
    if kind == "audio" and suffix in AUDIO_MIME_OVERRIDES:
        return AUDIO_MIME_OVERRIDES[suffix]
    return MIME_TYPES.get(suffix, "application/octet-stream")


def ffprobe(path) -> dict:
    done = subprocess.run(["ffprobe", "-v", "error", "-print_format", "json", "-show_format", "-show_streams",
                           str(path)], capture_output=True, text=True)
    if done.returncode != 0:
        reason = done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "ffprobe failed"
        raise MediaError(f"not a readable media file ({reason})")
    return json.loads(done.stdout)


def inspect(path, claimed_suffix: str | None = None) -> MediaInfo:
    """What the file holds and whether a browser plays it as it is. Raises MediaError when it has no
    usable stream or no duration. ``claimed_suffix`` is the extension its name gives (default: the path's)."""
    info = ffprobe(path)
    streams = [s for s in info.get("streams", []) if not s.get("disposition", {}).get("attached_pic")]
    videos = [s for s in streams if s.get("codec_type") == "video"]
    audios = [s for s in streams if s.get("codec_type") == "audio"]
    if not videos and not audios:
        raise MediaError("has no audio or video stream")
    duration = _duration(info, videos + audios)
    if duration is None:
        raise MediaError("has no duration")
    kind = "video" if videos else "audio"
    suffix = (claimed_suffix or Path(path).suffix).lower()
    container = EXTENSIONS.get(suffix)
    problems = []
    if container is None:
        problems.append(f"the extension {suffix or '(none)'} is not one of {', '.join(sorted(EXTENSIONS))}")
    elif info["format"].get("format_name") not in CONTAINERS[container][1]:
        problems.append(f"is {info['format'].get('format_name')}, not the {container} its extension says")
        container = None
    video_codec = videos[0].get("codec_name") if videos else None
    audio_codec = audios[0].get("codec_name") if audios else None
    if container is not None:
        _, _, video_ok, audio_ok = CONTAINERS[container]
        if videos and video_codec not in video_ok:
            problems.append(f"video codec {video_codec} is not one browsers play in {container} ({', '.join(video_ok) or 'audio only'})")
        if videos and videos[0].get("pix_fmt") not in VIDEO_PIXEL_FORMATS:
            problems.append(f"pixel format {videos[0].get('pix_fmt')} is not 4:2:0 ({', '.join(VIDEO_PIXEL_FORMATS)})")
        if audios and audio_codec not in audio_ok:
            problems.append(f"audio codec {audio_codec} is not one browsers play in {container} ({', '.join(audio_ok)})")
    if len(videos) > 1 or len(audios) > 1:
        problems.append(f"has {len(videos)} video and {len(audios)} audio streams; a browser plays only one of each")
    return MediaInfo(container, kind, video_codec, audio_codec, duration, "; ".join(problems), _tags(info))


def _tags(info):
    tags = [info["format"].get("tags", {})] + [s.get("tags", {}) for s in info.get("streams", [])]
    return " ".join(f"{k} {v}" for t in tags for k, v in t.items()).lower()


def _duration(info, streams):
    for value in [info["format"].get("duration")] + [s.get("duration") for s in streams]:
        try:
            seconds = float(value)
        except (TypeError, ValueError):
            continue
        if math.isfinite(seconds) and seconds > 0:
            return seconds
    return None


def check_decodes(path, seconds: float = DECODE_SECONDS) -> None:
    """Decode the first ``seconds`` of every stream; any decoder error raises MediaError."""
    done = subprocess.run(["ffmpeg", "-nostdin", "-hide_banner", "-v", "error", "-xerror", "-t", str(seconds),
                           "-i", str(path), "-map", "0:v?", "-map", "0:a?", "-f", "null", "-"],
                          capture_output=True, text=True)
    if done.returncode != 0 or done.stderr.strip():
        lines = done.stderr.strip().splitlines()
        raise MediaError(f"does not decode ({lines[-1] if lines else f'ffmpeg exit {done.returncode}'})")


def blind_leaks(file) -> list[str]:
    """Words of BLIND_WORDS found in the container or stream tags of a file (a path, or its MediaInfo)."""
    text = file.tags if isinstance(file, MediaInfo) else _tags(ffprobe(file))
    return [w for w in BLIND_WORDS if w in text]


def _run(args, what):
    done = subprocess.run(["ffmpeg", "-nostdin", "-hide_banner", "-v", "error", "-y", *args],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise MediaError(f"{what} failed ({done.stderr.strip().splitlines()[-1] if done.stderr.strip() else done.returncode})")


# Bit-exact muxing and no metadata, as the renderer writes (synthesis.render.video): nothing inside a
# stored file says which program, version, date or source made it.
STRIP_ARGS = ["-map_metadata", "-1", "-map_chapters", "-1", "-metadata", "title=", "-fflags", "+bitexact",
              "-flags:v", "+bitexact", "-flags:a", "+bitexact"]


def strip(src, dst, info: MediaInfo) -> None:
    """Copy the first video and audio stream of ``src`` to ``dst`` (same container), without metadata."""
    maps = ["-map", "0:v:0", "-map", "0:a:0?"] if info.kind == "video" else ["-map", "0:a:0"]
    extra = ["-movflags", "+faststart"] if info.container == "mp4" else []
    if info.container == "wav":
        extra = ["-rf64", "never"]
    _run(["-i", str(src), *maps, "-c", "copy", "-sn", "-dn", *STRIP_ARGS, *extra, "-f", MUXERS[info.container],
          str(dst)], "stripping metadata")


# Audio containers whose files tell their encoded size in their first bytes however they are padded to
# one size (the FLAC PADDING block's length, the ID3v2 tag's size, Ogg's comment page, an MP4's sample
# table): the encoded size of each condition of an item, which ranks them. A PCM WAV's size follows from its
# duration, rate and channels alone, so an item's files are stored as PCM WAV unless the importer is told
# to keep their format.
SIZE_REVEALING_AUDIO = frozenset({"flac", "mp3", "ogg", "mp4", "webm"})

# What transcoding writes, per (kind, container): the default containers play everywhere (PCM WAV holds
# the decoded samples, so speech loses nothing); the others serve items whose other files are already in them.
DEFAULT_CONTAINER = {"video": "mp4", "audio": "wav"}
ENCODERS = {
    ("video", "mp4"): ["-c:v", "libx264", "-preset", "medium", "-crf", "18", "-bf", "0", "-sc_threshold", "0",
                       "-pix_fmt", "yuv420p",
                       "-c:a", "aac", "-b:a", "192k", "-movflags", "+faststart"],
    ("video", "webm"): ["-c:v", "libvpx-vp9", "-crf", "30", "-b:v", "0", "-pix_fmt", "yuv420p", "-c:a", "libopus",
                        "-b:a", "128k"],
    ("audio", "flac"): ["-c:a", "flac"],
    ("audio", "wav"): ["-rf64", "never"],   # the codec follows the source (pcm_codec)
    ("audio", "mp3"): ["-c:a", "libmp3lame", "-q:a", "2"],
    ("audio", "ogg"): ["-c:a", "libopus", "-b:a", "128k"],
    ("audio", "mp4"): ["-c:a", "aac", "-b:a", "192k", "-movflags", "+faststart"],
    ("audio", "webm"): ["-c:a", "libopus", "-b:a", "128k"],
}


def pcm_codec(path) -> str:
    """The PCM WAV codec that holds the first audio stream of ``path`` as decoded: 24-bit for integer
    sources of more than 16 bits (24-bit FLAC or WAV), else 16-bit (16-bit sources; lossy codecs, which
    decode to floating point from 16-bit-class sources)."""
    audio = next((s for s in ffprobe(path).get("streams", []) if s.get("codec_type") == "audio"), {})
    integer = str(audio.get("sample_fmt", "")).startswith(("s32", "s24"))
    bits = int(audio.get("bits_per_raw_sample") or 0) or (32 if integer else 16)
    return "pcm_s24le" if integer and bits > 16 else "pcm_s16le"


def transcode(src, dst, kind: str, container: str | None = None) -> None:
    """Re-encode to what every browser plays: by default H.264 (yuv420p, even size) + AAC in MP4, or PCM
    WAV (pcm_codec)."""
    container = container or DEFAULT_CONTAINER[kind]
    maps = ["-map", "0:v:0", "-map", "0:a:0?", "-vf", "scale=trunc(iw/2)*2:trunc(ih/2)*2"] if kind == "video" \
        else ["-map", "0:a:0"]
    codec = ["-c:a", pcm_codec(src)] if (kind, container) == ("audio", "wav") else []
    _run(["-i", str(src), *maps, *codec, *ENCODERS[(kind, container)], *STRIP_ARGS, "-f", MUXERS[container],
          str(dst)], "transcoding")
