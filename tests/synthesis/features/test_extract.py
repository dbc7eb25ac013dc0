"""Streams of the synthetic corpus: aligned lengths, head pose agreeing with MOCAP_head."""
import numpy as np
import pytest

from synthesis.corpus import open_corpus
from synthesis.features import extract_streams
from synthesis.features.extract import head_from_mocap_head
from synthesis.features.faps import PRODUCED_FAPS


@pytest.fixture(scope="module")
def corpus(tiny_corpus):
    return open_corpus(tiny_corpus)


@pytest.fixture(scope="module")
def extracted(corpus):
    return [(u, extract_streams(corpus, u)) for u in corpus.utterances()[:6]]


def test_streams_are_aligned_to_the_motion_frames(corpus, extracted):
    for utt, streams in extracted:
        n_motion = len(corpus.markers(utt)[0])
        assert abs(len(streams) - n_motion) <= 1
        assert abs(len(streams) / 120 - corpus.audio_duration(utt)) < corpus.length_tolerance_s
        assert streams.speech.shape == (len(streams), 6) and streams.head.shape == (len(streams), 3)
        assert np.isfinite(streams.speech).all() and np.isfinite(streams.head).all()


def test_head_from_raw_markers_agrees_with_mocap_head(corpus, extracted):
    for utt, streams in extracted:
        difference = np.degrees(np.abs(streams.head - head_from_mocap_head(corpus, utt))).max()
        assert difference < 1e-3, f"{utt.id}: {difference} deg"


def test_eyebrow_is_faps_31_to_36_and_the_mask_lists_the_produced_faps(extracted):
    for _, streams in extracted:
        np.testing.assert_array_equal(streams.eyebrow, streams.faps[:, 30:36])
        assert list(np.flatnonzero(streams.mask.all(axis=0)) + 1) == list(PRODUCED_FAPS)


def test_f0_lies_in_the_speakers_pitch_range(extracted):
    for utt, streams in extracted:
        low, high = (100, 500) if utt.gender == "F" else (60, 300)
        assert low <= streams.speech[:, 0].min() and streams.speech[:, 0].max() <= high


def test_without_raw_face_markers_the_head_comes_from_mocap_head(corpus_copy):
    # A real IEMOCAP release keeps hand markers in MOCAP_hand.
    from synthesis.corpus import CorpusFormatError

    corpus = open_corpus(corpus_copy)
    utt = corpus.utterances()[0]
    path = corpus.motion_path(utt, "MOCAP_hand")
    path.write_text("Frame# Time RTHM LTHM\nX Y Z X Y Z\n1 0.0083 1 2 3 4 5 6\n")
    assert not corpus.has_raw_face_markers(utt)
    with pytest.raises(CorpusFormatError, match="MOCAP_hand does not list the 55 face markers"):
        corpus.raw_markers(utt)
    streams = extract_streams(corpus, utt)
    np.testing.assert_array_equal(streams.head, np.radians(corpus.head(utt)[:, :3]))


def test_audio_shorter_than_the_motion_is_an_error(corpus_copy):
    import wave

    from synthesis.corpus import CorpusFormatError

    corpus = open_corpus(corpus_copy)
    utt = corpus.utterances()[0]
    with wave.open(str(utt.wav_path), "rb") as wav:
        params, frames = wav.getparams(), wav.readframes(wav.getnframes())
    with wave.open(str(utt.wav_path), "wb") as wav:
        wav.setparams(params)
        wav.writeframes(frames[: len(frames) // 2])
    with pytest.raises(CorpusFormatError, match=f"{utt.id}.wav: lasts .* but .*{utt.id}.txt has"):
        extract_streams(corpus, utt)
