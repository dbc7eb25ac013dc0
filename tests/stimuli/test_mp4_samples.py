"""stimuli.mp4_samples: one sample table for an item's MP4s, the decoded pictures and sound unchanged."""
import json
import subprocess

import pytest

from stimuli.mp4_samples import NoVideoTrack, SampleLayoutError, equalize, filler, read_tracks

from .conftest import ffmpeg, make_audio, mp4_head

# As synthesis.render.video encodes: no B-frames, no scene-cut key frames, bit-exact, no metadata.
ENCODE = ["-c:v", "libx264", "-bf", "0", "-sc_threshold", "0", "-pix_fmt", "yuv420p", "-c:a", "aac", "-b:a", "128k",
          "-movflags", "+faststart", "-fflags", "+bitexact", "-flags:v", "+bitexact", "-flags:a", "+bitexact",
          "-map_metadata", "-1", "-shortest"]


@pytest.fixture(scope="module")
def two_conditions(tmp_path_factory):
    """One item's two "conditions": the same sound under a moving picture and under a still one, so the
    moving one encodes several times larger, as a head that moves does against one that does not."""
    folder = tmp_path_factory.mktemp("item")
    ffmpeg("-f", "lavfi", "-i", "sine=frequency=300:duration=2", folder / "a.wav")
    for name, source in (("moving", "testsrc=size=160x120:rate=25:duration=2"),
                         ("still", "color=c=gray:size=160x120:rate=25:duration=2")):
        ffmpeg("-f", "lavfi", "-i", source, "-i", folder / "a.wav", *ENCODE, folder / f"{name}.mp4")
    return {name: (folder / f"{name}.mp4").read_bytes() for name in ("moving", "still")}, folder


def decoded(path):
    """Every decoded picture and sound frame's MD5 (ffmpeg's framemd5 muxer), the header lines left out."""
    out = subprocess.run(["ffmpeg", "-v", "error", "-i", str(path), "-f", "framemd5", "-"], check=True,
                         capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if not line.startswith("#")]


def streams(path):
    out = subprocess.run(["ffprobe", "-v", "error", "-show_streams", "-show_format", "-of", "json", str(path)],
                         check=True, capture_output=True, text=True).stdout
    info = json.loads(out)
    info["format"].pop("filename")
    return info


def test_filler_nal_units_are_exact():
    assert filler(6, 4) == bytes.fromhex("00000002 0c 80")
    assert filler(9, 4) == bytes.fromhex("00000005 0c ffffff 80")
    assert filler(5, 2) == bytes.fromhex("0003 0c ff 80")


def test_the_sizes_once_told_the_conditions_apart(two_conditions):
    files, _ = two_conditions
    sizes = {name: [len(s) for s in read_tracks(data)[1][0].samples] for name, data in files.items()}
    assert sum(sizes["moving"]) > 3 * sum(sizes["still"])   # what a rater could read from 4 kB of each
    assert streams_differ_in_bit_rate(two_conditions)


def streams_differ_in_bit_rate(two_conditions):
    _, folder = two_conditions
    rates = {name: [s["bit_rate"] for s in streams(folder / f"{name}.mp4")["streams"]] for name in ("moving", "still")}
    return rates["moving"][0] != rates["still"][0]


def test_equalised_files_share_every_byte_but_the_samples_and_decode_as_before(two_conditions, tmp_path):
    files, folder = two_conditions
    out = equalize(files)
    assert len({len(data) for data in out.values()}) == 1
    assert len({mp4_head(data) for data in out.values()}) == 1           # moov (stsz, stco, btrt ...) identical
    for name, data in out.items():
        (tmp_path / f"{name}.mp4").write_bytes(data)
        assert decoded(tmp_path / f"{name}.mp4") == decoded(folder / f"{name}.mp4")  # pictures and sound
    assert streams(tmp_path / "moving.mp4") == streams(tmp_path / "still.mp4")      # ffprobe sees one file
    tracks = {name: read_tracks(data)[1] for name, data in out.items()}
    assert [len(s) for s in tracks["moving"][0].samples] == [len(s) for s in tracks["still"][0].samples]


def test_equalising_twice_changes_nothing_but_the_filler(two_conditions):
    once = equalize(two_conditions[0])
    twice = equalize(once)
    assert {len(d) for d in twice.values()} == {len(next(iter(once.values()))) + 6 * 50}  # 50 frames, 6 bytes each


def test_files_of_different_structure_are_refused_and_audio_only_is_said(two_conditions, tmp_path):
    files, folder = two_conditions
    ffmpeg("-f", "lavfi", "-i", "testsrc=size=160x120:rate=25:duration=2", "-i", folder / "a.wav", "-c:v", "libx264",
           "-bf", "3", "-pix_fmt", "yuv420p", "-c:a", "aac", "-shortest", "-movflags", "+faststart",
           tmp_path / "bframes.mp4")
    ffmpeg("-f", "lavfi", "-i", "testsrc=size=160x120:rate=25:duration=1", "-i", folder / "a.wav", *ENCODE,
           tmp_path / "shorter.mp4")
    for other in ("bframes", "shorter"):
        with pytest.raises(SampleLayoutError):
            equalize({"moving": files["moving"], other: (tmp_path / f"{other}.mp4").read_bytes()})
    a, b = make_audio(tmp_path / "a.m4a", 1.0, 300), make_audio(tmp_path / "b.m4a", 1.0, 900)
    with pytest.raises(NoVideoTrack):
        equalize({"a": a.read_bytes(), "b": b.read_bytes()})
