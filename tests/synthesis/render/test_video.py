"""Encoded videos: frame count, codecs, duration and stripped metadata, checked with ffprobe."""
import json
import wave

import numpy as np
import pytest

from synthesis.conditions import CONDITIONS
from synthesis.render import render_video
from synthesis.render.video import probe

SR = 16000


def write_wav(path, seconds):
    t = np.arange(int(round(SR * seconds))) / SR
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(SR)
        w.writeframes((8000 * np.sin(2 * np.pi * 200 * t)).astype(np.int16).tobytes())
    return path


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("video")
    wav = write_wav(tmp / "jdbn3_original_ses01f.wav", 0.62)
    faps = np.zeros((50, 68))          # 120 fps for 0.42 s: shorter than the audio, padded
    faps[:, 2] = np.linspace(0, 600, 50)
    faps[:, 48] = 20000
    out = tmp / "a1b2c3.mp4"
    info = render_video(faps, 120, wav, out, size=(160, 120), video_fps=25)
    return out, info, probe(out)


def test_video_has_h264_high_yuv420p_and_aac(video):
    _, _, p = video
    kinds = {s["codec_type"]: s for s in p["streams"]}
    assert kinds["video"]["codec_name"] == "h264"
    assert kinds["video"]["profile"] == "High"
    assert kinds["video"]["pix_fmt"] == "yuv420p"
    assert (kinds["video"]["width"], kinds["video"]["height"]) == (160, 120)
    assert kinds["audio"]["codec_name"] == "aac"


def test_video_frame_count_and_duration_match_the_audio_within_a_frame(video):
    _, info, p = video
    v = next(s for s in p["streams"] if s["codec_type"] == "video")
    assert int(v["nb_read_frames"]) == info["frames"] == round(0.62 * 25)
    assert v["r_frame_rate"] == "25/1"
    assert abs(float(v["duration"]) - 0.62) <= 1 / 25
    assert abs(float(p["format"]["duration"]) - 0.62) <= 1 / 25


def test_no_metadata_names_a_condition_a_model_or_the_source_files(video):
    out, _, p = video
    text = json.dumps([p["format"].get("tags", {})] + [s.get("tags", {}) for s in p["streams"]]).lower()
    for word in list(CONDITIONS) + ["separate", "ses01f", "title", "comment", "synthesis"]:
        assert word not in text
    raw = out.read_bytes().lower()
    for word in CONDITIONS:
        assert word.encode() not in raw
    assert b"ses01f" not in raw


def test_the_file_is_faststart_moov_before_mdat(video):
    raw = video[0].read_bytes()
    assert raw.find(b"moov") < raw.find(b"mdat")


def test_a_bad_wav_is_reported_with_its_name(tmp_path):
    bad = tmp_path / "broken.wav"
    bad.write_bytes(b"not a wav")
    with pytest.raises(ValueError, match="broken.wav"):
        render_video(np.zeros((4, 68)), 120, bad, tmp_path / "x.mp4", size=(160, 120))
    assert not (tmp_path / "x.mp4").exists()


def test_faps_are_resampled_linearly_to_the_video_frame_times_and_padded_with_the_last():
    from synthesis.render import resample_faps

    faps = np.zeros((13, 68))
    faps[:, 2] = np.arange(13) * 10.0          # 120 fps: value 10 per 1/120 s
    out = resample_faps(faps, 120, 30, 6)
    np.testing.assert_allclose(out[:, 2], [0, 40, 80, 120, 120, 120])  # t = 0, 1/30, ...; held past 0.1 s
    assert out.shape == (6, 68)
    np.testing.assert_allclose(resample_faps(faps, 120, 240, 3)[:, 2], [0, 5, 10])
    with pytest.raises(ValueError, match=r"shape \(T, 68\)"):
        resample_faps(np.zeros((5, 60)), 120, 30, 3)
