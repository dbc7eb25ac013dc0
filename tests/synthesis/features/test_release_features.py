"""Features from files in the public release's format (tests/synthesis/corpus/release_fixture.py)."""
import re
import warnings

import numpy as np
import pytest

from synthesis.__main__ import main
from synthesis.corpus import CorpusFormatError, open_corpus
from synthesis.corpus.base import CorpusWarning
from synthesis.corpus.iemocap import FrameCountWarning, ResampledAudioWarning, read_wav_info
from synthesis.corpus.mocap_format import TruncatedRowWarning
from synthesis.features import SkippedUtterance
from synthesis.features.extract import extract_streams, speaker_neutral
from synthesis.features.neutral import NeutralMarkerWarning

from ..corpus.release_fixture import STEP, marker_rows, n_frames, wav_bytes

F000, F001, F003 = "Ses01F_impro01_F000", "Ses01F_impro01_F001", "Ses01F_impro01_F003"


def opened(root):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CorpusWarning)
        return open_corpus(root)


def rotated(root, utt):
    return root / "Session1" / "sentences" / "MOCAP_rotated" / "Ses01F_impro01" / f"{utt}.txt"


def test_streams_of_a_release_utterance(release_root):
    corpus = opened(release_root)
    streams = extract_streams(corpus, F000)
    assert len(streams) == 233
    np.testing.assert_allclose(streams.head, np.radians(corpus.head(F000)[:, :3]), atol=1e-9)
    # The wav's pitch is 210 Hz * (1 + 0.05 sin(2 pi 1.5 t)): Praat's F0 at the motion frame times follows it.
    times, _ = corpus.markers(F000)
    expected = 210 * (1 + 0.05 * np.sin(2 * np.pi * 1.5 * times))
    inner = slice(10, -10)
    assert np.abs(streams.speech[inner, 0] - expected[inner]).max() < 3.0


def test_whole_utterance_missing_marker_masks_its_faps_and_a_short_run_is_interpolated(release_root):
    streams = extract_streams(opened(release_root), F001)
    assert not streams.mask[:, 18].any()            # FAP 19 close_t_l_eyelid: LLID missing throughout
    assert streams.mask[:, 19].all()                # FAP 20 from RLID
    assert np.isfinite(streams.eyebrow).all() and streams.mask[:, 30:36].all()   # LBRO2's 12-frame gap filled


def test_neutral_window_comes_from_the_complete_neutral_utterance(release_root):
    neutral, _ = speaker_neutral(opened(release_root), "Ses01F")
    assert neutral.window[0] == F000 and neutral.complete
    assert neutral.utterance_ids == (F000, F001) and neutral.missing == ()


def _drop_marker(root, utt, marker, start, end, first_frame, first_time):
    path = rotated(root, utt)
    lines = path.read_text().split("\n")
    lines[2:-1] = marker_rows(first_frame, first_time, n_frames(start, end), {marker: None})
    path.write_text("\n".join(lines))


def test_a_marker_missing_from_all_neutral_material_is_reported_once_and_masks_its_faps(release_copy):
    _drop_marker(release_copy, F000, "LLID", 6.2901, 8.2357, 755, 0.00521)
    corpus = opened(release_copy)
    with pytest.warns(NeutralMarkerWarning) as record:
        streams = extract_streams(corpus, F003)
    messages = [str(w.message) for w in record if w.category is NeutralMarkerWarning]
    assert len(messages) == 1
    assert "Ses01F: marker(s) LLID missing from all 2 neutral utterance(s) searched; the FAPs that use them are " \
           "masked" in messages[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error", NeutralMarkerWarning)      # memoised: not reported again
        extract_streams(corpus, F003)
    for fap in (19, 20, 37, 38, 39, 40):                        # need LLID, or ES / IRISD measured with it
        assert not streams.mask[:, fap - 1].any(), fap
    assert streams.mask[:, 30:36].all() and np.isfinite(streams.eyebrow).all()


def test_an_eyebrow_marker_missing_from_all_neutral_material_skips_the_speaker_with_the_reason(release_copy):
    _drop_marker(release_copy, F000, "RBRO1", 6.2901, 8.2357, 755, 0.00521)
    _drop_marker(release_copy, F001, "RBRO1", 14.8872, 16.9175, 1759, 0.00774)
    with pytest.warns(NeutralMarkerWarning):
        with pytest.raises(SkippedUtterance, match=re.escape(
                "Ses01F: marker(s) RBRO1 (needed for the eyebrow stream) missing from all of the speaker's neutral")):
            extract_streams(opened(release_copy), F003)


def test_other_sample_rate_is_resampled_with_a_counted_warning(release_copy):
    wav = release_copy / "Session1" / "sentences" / "wav" / "Ses01F_impro01" / f"{F003}.wav"
    reference = extract_streams(opened(release_copy), F003)
    wav.write_bytes(wav_bytes(1.5, rate=48000))       # the same tone at 48 kHz
    assert read_wav_info(wav).sample_rate == 48000
    with pytest.warns(ResampledAudioWarning, match=re.escape(f"{wav}: sampled at 48000 Hz") + ".*resampled to 16000"):
        resampled = extract_streams(opened(release_copy), F003)
    np.testing.assert_allclose(resampled.speech[10:-10, 0], reference.speech[10:-10, 0], rtol=0.01)


def test_truncated_row_is_trimmed_and_counted_by_features_build(release_copy, tmp_path, capsys):
    path = rotated(release_copy, F003)
    text = path.read_text()
    path.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 200])
    with pytest.warns(TruncatedRowWarning), pytest.warns(FrameCountWarning):
        streams = extract_streams(opened(release_copy), F003)
    assert len(streams) == n_frames(20.5, 22.0) - 1
    code = main(["features", "build", "--corpus", str(release_copy), "--cache", str(tmp_path)])
    out, err = capsys.readouterr()
    assert code == 0
    assert "IEMOCAP: 6 utterances, 5 built, 0 already cached, 1 skipped, 0 failed" in out
    assert f"warning: {path}:{n_frames(20.5, 22.0) + 2}: skipped 1 truncated final row" in err
    assert f"warning: {path}: {n_frames(20.5, 22.0) - 1} frames, 1 fewer than" in err
    assert "skipped: Ses01F_impro01_F002: " in err and "the wav file is empty (0 bytes)" in err


def test_step_of_the_release_is_used_for_the_alignment_check(release_root):
    corpus = opened(release_root)
    # 233 frames last 1.9436 s at the release's step, 1.9417 s at 1/120: both within 0.1 s of the wav.
    corpus.check_alignment(F000, 233, STEP)
    with pytest.raises(CorpusFormatError, match=r"has 120 frames \(1\.001 s at 119\.88 fps\)"):
        corpus.check_alignment(F000, 120, STEP)


def test_motion_times_outside_the_wav_are_an_error_not_edge_values_repeated(release_copy):
    """Time counts from the utterance's start. Written on the dialog's clock (the turn starts 2.0 s in),
    every speech contour would be sampled past the wav's end: its last values repeated, with no error."""
    corpus = opened(release_copy)
    times, _ = corpus.markers(F000)
    corpus.check_alignment(F000, len(times), STEP, times)
    path = corpus.motion_path(corpus.utterance(F000), "MOCAP_rotated")
    lines = path.read_text().split("\n")
    for i in range(2, len(lines)):
        tokens = lines[i].split(" ")
        if len(tokens) > 2:
            tokens[1] = f"{float(tokens[1]) + 2.0:.5f}"
            lines[i] = " ".join(tokens)
    path.write_text("\n".join(lines))
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}: its Time column runs from 2.") +
                       r"\d+ to 3\.\d+ s, but .*F000\.wav lasts 1\.\d+ s; Time counts seconds from the utterance's start"):
        extract_streams(opened(release_copy), F000)
