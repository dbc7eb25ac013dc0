"""F0 and RMS of signals with a known answer, unvoiced interpolation, and frame alignment."""
import subprocess

import numpy as np
import parselmouth
import pytest
from parselmouth.praat import call

from synthesis.features.prosody import ProsodyError, interpolate_unvoiced, pitch_range, speech_features


def sox_tone(path, wave, hz, seconds=1.0, volume=0.5):
    subprocess.run(["sox", "-n", "-r", "16000", "-b", "16", str(path), "synth", str(seconds), wave, str(hz),
                    "vol", str(volume)], check=True)
    return path


def espeak_at_flat_pitch(tmp_path, voice, hz):
    """An espeak-ng sentence resynthesised by Praat (PSOLA) on a flat pitch tier: its true F0 is ``hz``."""
    raw = tmp_path / "espeak.wav"
    subprocess.run(["espeak-ng", "-v", voice, "-w", str(raw), "The quick brown fox jumps over the lazy dog"],
                   check=True)
    sound = parselmouth.Sound(str(raw))
    manipulation = call(sound, "To Manipulation", 0.01, 50, 600)
    tier = call("Create PitchTier", "flat", 0, sound.duration)
    call(tier, "Add point", sound.duration / 2, float(hz))
    call([tier, manipulation], "Replace pitch tier")
    out = tmp_path / f"flat{hz}.wav"
    call(manipulation, "Get resynthesis (overlap-add)").save(str(out), "WAV")
    return out, sound.duration


@pytest.mark.parametrize("wave, hz, gender", [("sawtooth", 120, "M"), ("sine", 220, "F"), ("square", 90, "M")])
def test_f0_of_a_tone_is_recovered_within_2_percent(tmp_path, wave, hz, gender):
    speech = speech_features(sox_tone(tmp_path / "tone.wav", wave, hz), gender, 120)
    assert np.median(speech[:, 0]) == pytest.approx(hz, rel=0.02)
    assert np.abs(speech[10:-10, 0] - hz).max() < 0.02 * hz


@pytest.mark.parametrize("voice, hz, gender", [("en-us", 110, "M"), ("en-us+f3", 230, "F")])
def test_f0_of_espeak_speech_with_known_pitch_is_recovered_within_2_percent(tmp_path, voice, hz, gender):
    wav, seconds = espeak_at_flat_pitch(tmp_path, voice, hz)
    speech = speech_features(wav, gender, int(seconds * 120))
    assert np.median(speech[:, 0]) == pytest.approx(hz, rel=0.02)


def test_rms_of_a_sine_is_amplitude_over_root_two(tmp_path):
    speech = speech_features(sox_tone(tmp_path / "tone.wav", "sine", 200, volume=0.4), "F", 120)
    np.testing.assert_allclose(speech[10:-10, 1], 0.4 / np.sqrt(2), rtol=0.02)


def test_derivatives_of_a_steady_tone_vanish_and_frame_count_matches(tmp_path):
    speech = speech_features(sox_tone(tmp_path / "tone.wav", "sine", 200), "F", 121)
    assert speech.shape == (121, 6)
    assert np.abs(speech[20:-20, 2]).max() < 0.05 * 200 and np.abs(speech[20:-20, 4]).max() < 200


def test_unvoiced_frames_are_interpolated_linearly():
    f0 = np.array([0, 100, 0, 0, 130, 0, 0], dtype=float)
    np.testing.assert_allclose(interpolate_unvoiced(f0), [100, 100, 110, 120, 130, 130, 130])


def test_silence_has_no_pitch(tmp_path):
    path = tmp_path / "silence.wav"
    subprocess.run(["sox", "-n", "-r", "16000", "-b", "16", str(path), "trim", "0", "0.5"], check=True)
    with pytest.raises(ProsodyError, match="silence.wav: no voiced frame"):
        speech_features(path, "M", 60)


def test_pitch_ranges_per_gender_and_override():
    assert pitch_range("F") == (100.0, 500.0) and pitch_range("M") == (60.0, 300.0)
    assert pitch_range("M", {"M": (50.0, 250.0)}) == (50.0, 250.0)
    with pytest.raises(ValueError, match="no pitch range for gender 'X'"):
        pitch_range("X")
