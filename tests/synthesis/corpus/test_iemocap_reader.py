"""The reader gives the hand-written fixture's exact values."""
import json

import numpy as np
import pytest

from synthesis.corpus import CorpusFormatError, open_corpus
from synthesis.corpus.base import MARKERS
from synthesis.corpus.iemocap import parse_utterance_id

from .conftest import FIXTURE, UTT


@pytest.fixture(scope="module")
def corpus():
    return open_corpus(FIXTURE)


def test_label_and_metadata_of_a_root_without_metadata_is_iemocap(corpus):
    assert corpus.label == "IEMOCAP"
    assert corpus.metadata == {"corpus_id": "IEMOCAP", "synthetic": False, "seed": None}


def test_synthetic_metadata_gives_the_synthetic_label(mini_copy):
    (mini_copy / "metadata.json").write_text(json.dumps({"corpus_id": "s7", "synthetic": True, "seed": 7}))
    corpus = open_corpus(mini_copy)
    assert corpus.label == "synthetic corpus s7"
    assert corpus.metadata["seed"] == 7


def test_metadata_without_required_fields_is_rejected(mini_copy):
    (mini_copy / "metadata.json").write_text(json.dumps({"synthetic": True}))
    with pytest.raises(CorpusFormatError, match=r"metadata.json: missing field\(s\) corpus_id, seed"):
        open_corpus(mini_copy)


def test_speakers_and_utterances(corpus):
    assert corpus.speakers() == ["Ses01F", "Ses01M"]
    assert [u.id for u in corpus.utterances()] == ["Ses01F_impro01_F000", "Ses01F_impro01_F001", "Ses01F_script01_1_F000"]
    everything = corpus.utterances(with_motion=False)
    assert [u.id for u in everything if not u.has_motion] == ["Ses01F_impro01_M000"]
    assert [u.id for u in corpus.utterances(speaker="Ses01M", with_motion=False)] == ["Ses01F_impro01_M000"]
    assert corpus.utterances(speaker="Ses01M") == []


def test_utterance_fields_come_from_emo_evaluation_and_transcription(corpus):
    utt = corpus.utterance(UTT)
    assert (utt.speaker, utt.gender, utt.session, utt.dialog) == ("Ses01F", "F", 1, "Ses01F_impro01")
    assert (utt.emotion, utt.start, utt.end, utt.vad) == ("neu", 6.2901, 8.2357, (2.5, 2.5, 2.5))
    assert utt.transcript == "Excuse me."
    assert utt.wav_path.name == f"{UTT}.wav" and utt.wav_path.exists()
    scripted = corpus.utterance("Ses01F_script01_1_F000")
    assert (scripted.dialog, scripted.emotion, scripted.transcript) == ("Ses01F_script01_1", "ang", "What did you do that for?")
    male = corpus.utterance("Ses01F_impro01_M000")
    assert (male.speaker, male.has_motion, male.emotion) == ("Ses01M", False, "fru")


def test_markers_exact_values(corpus):
    times, xyz = corpus.markers(UTT)
    np.testing.assert_array_equal(times, [0.0083, 0.0166, 0.0249])
    assert xyz.shape == (3, 55, 3)
    nose = MARKERS.index("MNOSE")
    np.testing.assert_array_equal(xyz[2, nose], [25.02, 25.12, 25.22])
    brow = MARKERS.index("LBRO2")
    assert np.isnan(xyz[1, brow]).all() and np.isfinite(np.delete(xyz[1], brow, axis=0)).all()
    np.testing.assert_array_equal(xyz[0, MARKERS.index("RHD")], [54.0, 54.1, 54.2])


def test_raw_markers_and_head_exact_values(corpus):
    _, raw = corpus.raw_markers(UTT)
    np.testing.assert_array_equal(raw[1, 0], [100.01, 100.11, 100.21])
    head = corpus.head(UTT)
    np.testing.assert_array_equal(head, [[1.5, -2.25, 0.0, 10, -20, 30], [2.5, -2.25, 0.5, 10, -20, 31],
                                         [3.5, -2.25, 1.0, 10, -20, 32]])


def test_turn_of_the_other_actor_has_no_motion(corpus):
    with pytest.raises(CorpusFormatError, match="Ses01F_impro01_M000: spoken by M while the F actor wore the markers"):
        corpus.markers("Ses01F_impro01_M000")


def test_audio_duration_and_alignment(corpus):
    assert corpus.audio_duration(UTT) == pytest.approx(400 / 16000)
    corpus.check_alignment(UTT, 3)


@pytest.mark.parametrize("name, parts", [
    ("Ses01F_impro01_F000", ("Ses01F_impro01", "01", "F", "F", "000")),
    ("Ses03F_script01_1_M037", ("Ses03F_script01_1", "03", "F", "M", "037")),
    ("Ses05M_impro03a_F012", ("Ses05M_impro03a", "05", "M", "F", "012")),
])
def test_utterance_names(name, parts):
    got = parse_utterance_id(name)
    assert (got["dialog"], got["session"], got["wearer"], got["speaker"], got["turn"]) == parts


@pytest.mark.parametrize("name", ["Ses01F_impro01_X000", "Ses1F_impro01_F000", "Ses01F_impro01_MXX0", "Ses01F_lunch_F000"])
def test_bad_utterance_names(name):
    with pytest.raises(ValueError, match="not an IEMOCAP utterance name"):
        parse_utterance_id(name)


def test_writers_round_trip_through_the_readers(tmp_path):
    from synthesis.corpus.mocap_format import read_head_file, read_marker_file, write_head_file, write_marker_file

    rng = np.random.default_rng(0)
    times = np.arange(30) / 120
    xyz = np.round(rng.normal(0, 50, (30, 55, 3)), 4)
    xyz[3:9, 7] = np.nan
    write_marker_file(tmp_path / "m.txt", times, xyz)
    frames, got_times, got = read_marker_file(tmp_path / "m.txt")
    np.testing.assert_array_equal(frames, np.arange(1, 31))
    np.testing.assert_allclose(got_times, times, atol=5e-5)
    np.testing.assert_array_equal(got, xyz)
    head = np.round(rng.normal(0, 5, (30, 6)), 4)
    write_head_file(tmp_path / "h.txt", times, head)
    np.testing.assert_array_equal(read_head_file(tmp_path / "h.txt")[2], head)
