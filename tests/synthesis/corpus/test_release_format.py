"""The reader on files written in the public release's format (release_fixture.py), and every malformed case of #10."""
import math
import re
import struct
import warnings

import numpy as np
import pytest

from synthesis.corpus import CorpusFormatError, open_corpus
from synthesis.corpus.base import MARKERS
from synthesis.corpus.iemocap import (FrameCountWarning, IndexWarning, MissingFileWarning, common_length,
                                      read_wav_info)
from synthesis.corpus.mocap_format import TruncatedRowWarning, read_marker_file

from .release_fixture import BROW_LIFT, FACE, LABELS, STEP, n_frames, wav_bytes

F000 = "Ses01F_impro01_F000"
F001 = "Ses01F_impro01_F001"


def opened(root):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IndexWarning)
        return open_corpus(root)


def rotated_file(root, utt=F000):
    dialog = utt.rsplit("_", 1)[0]
    return root / f"Session{int(utt[3:5])}" / "sentences" / "MOCAP_rotated" / dialog / f"{utt}.txt"


def head_file(root, utt=F000):
    return rotated_file(root, utt).parents[2] / "MOCAP_head" / utt.rsplit("_", 1)[0] / f"{utt}.txt"


def wav_file(root, utt=F000):
    return rotated_file(root, utt).parents[2] / "wav" / utt.rsplit("_", 1)[0] / f"{utt}.wav"


# -- the release's own format --------------------------------------------------------------------

def test_the_fixture_has_the_release_header():
    assert LABELS.split()[:3] == ["X01", "Y01", "Z01"] and LABELS.split()[-6:] == ["X60", "Y60", "Z60", "X61", "Y61", "Z61"]
    assert len(LABELS.split()) == 165 and "X54" not in LABELS and "X59" not in LABELS


def test_numbered_labels_dialog_frame_numbers_and_the_119_88_fps_step(release_root):
    frames, times, xyz = read_marker_file(rotated_file(release_root))
    count = n_frames(6.2901, 8.2357)
    assert count == 233
    np.testing.assert_array_equal(frames, np.arange(755, 988))          # counted from the dialog start
    np.testing.assert_allclose(times[:3], [0.00521, 0.01355, 0.02189], atol=6e-6)
    assert np.median(np.diff(times)) == pytest.approx(STEP, abs=1e-5)
    tnose = MARKERS.index("TNOSE")
    np.testing.assert_array_equal(xyz[:, tnose], 0.0)
    lbro1 = MARKERS.index("LBRO1")
    assert xyz[15, lbro1, 1] == pytest.approx(round(FACE[lbro1, 1] + BROW_LIFT * math.sin(math.pi / 2), 5), abs=1e-9)
    assert xyz[0, 0, 0] == pytest.approx(round(FACE[0, 0], 5), abs=1e-9)


def test_a_marker_missing_for_a_whole_utterance_and_a_nan_run(release_root):
    _, _, xyz = read_marker_file(rotated_file(release_root, F001))
    llid, lbro2 = MARKERS.index("LLID"), MARKERS.index("LBRO2")
    assert np.isnan(xyz[:, llid]).all()
    missing = np.flatnonzero(np.isnan(xyz[:, lbro2]).any(axis=1))
    np.testing.assert_array_equal(missing, np.arange(40, 52))
    others = np.delete(xyz, [llid, lbro2], axis=1)
    assert np.isfinite(others).all()


def test_head_file_with_two_header_lines(release_root):
    corpus = opened(release_root)
    head = corpus.head(F000)
    assert head.shape == (233, 6)
    np.testing.assert_allclose(head[20], [round(0.5 * math.sin(1.0), 5), -1.25, round(2 * math.sin(20 / 30), 5),
                                          12.5, -3.0, 100.2], atol=1e-9)


def test_mocap_hand_is_optional_and_head_pose_comes_from_mocap_head(release_root):
    corpus = opened(release_root)
    assert not corpus.motion_path(F000, "MOCAP_hand").exists()
    assert corpus.has_raw_face_markers(F000) is False
    assert corpus.motion_path(F000, "MOCAP_hand") not in corpus.source_files(corpus.utterance(F000))
    with pytest.raises(CorpusFormatError, match="use head\\(\\) from MOCAP_head"):
        corpus.raw_markers(F000)


def test_emo_evaluation_blocks_evaluator_lines_xxx_and_ignored_files(release_root):
    corpus = opened(release_root)
    emo_dir = release_root / "Session1" / "dialog" / "EmoEvaluation"
    assert (emo_dir / "Categorical").is_dir() and (emo_dir / "Attribute").is_dir()
    assert (emo_dir / "._Ses01F_impro01.txt").exists()
    ids = [u.id for u in corpus.utterances(with_motion=False)]
    assert ids == ["Ses01F_impro01_F000", "Ses01F_impro01_F001", "Ses01F_impro01_F002", "Ses01F_impro01_F003",
                   "Ses01F_impro01_M000", "Ses05M_impro01_M000", "Ses05M_impro01_M001", "Ses05M_script01_1b_F000",
                   "Ses05M_script01_1b_M000"]
    utt = corpus.utterance(F000)
    assert (utt.emotion, utt.start, utt.end, utt.vad) == ("neu", 6.2901, 8.2357, (2.5, 3.0, 3.0))
    assert corpus.utterance("Ses01F_impro01_F002").emotion == "xxx"


def test_transcriptions_skip_noise_turns_and_speaker_only_lines(release_root):
    corpus = opened(release_root)
    assert corpus.utterance(F000).transcript == "Excuse me."
    assert corpus.utterance("Ses01F_impro01_M000").transcript == "Do you have your forms?"
    assert [p for p in corpus.problems if "transcri" in p.path] == []


def test_wav_header_is_read(release_root):
    info = opened(release_root).audio_info(F000)
    assert (info.sample_rate, info.channels, info.bits) == (16000, 1, 16)
    assert info.duration == pytest.approx(8.2357 - 6.2901, abs=1 / 16000)


def test_ses05m_script01_1b_without_motion_folder_is_a_counted_skip(release_root):
    with pytest.warns(IndexWarning, match="Ses05M_script01_1b: no motion folder of its own"):
        corpus = open_corpus(release_root)
    [note] = corpus.problems
    assert note.severity == "warning" and note.path.endswith("MOCAP_rotated/Ses05M_script01_1b")
    with pytest.warns(MissingFileWarning, match=r"skipped 1 utterance\(s\) with missing files"):
        ids = [u.id for u in corpus.utterances(speaker="Ses05M")]
    assert ids == ["Ses05M_impro01_M000", "Ses05M_impro01_M001"]


def test_ses05m_script01_1b_motion_found_in_the_script01_1_folder_is_used(release_copy):
    utt = "Ses05M_script01_1b_M000"
    for folder in ("MOCAP_rotated", "MOCAP_head"):
        source = release_copy / "Session5" / "sentences" / folder / "Ses05M_impro01" / "Ses05M_impro01_M001.txt"
        target = release_copy / "Session5" / "sentences" / folder / "Ses05M_script01_1" / f"{utt}.txt"
        target.write_text(source.read_text())
    corpus = opened(release_copy)
    assert corpus.motion_path(utt, "MOCAP_rotated").parent.name == "Ses05M_script01_1"
    assert utt in [u.id for u in corpus.utterances(speaker="Ses05M")]
    assert corpus.markers(utt)[1].shape == (n_frames(6.0, 7.5), 55, 3)


# -- malformed cases ----------------------------------------------------------------------------

def edit_line(path, index, edit):
    lines = path.read_text().split("\n")
    lines[index] = edit(lines[index])
    path.write_text("\n".join(lines))
    return path


def test_plain_and_numbered_labels_both_read_the_same(release_copy):
    path = rotated_file(release_copy)
    _, _, numbered = read_marker_file(path)
    edit_line(path, 1, lambda line: " ".join(["X Y Z"] * 55))
    _, _, plain = read_marker_file(path)
    np.testing.assert_array_equal(numbered, plain)


def test_labels_out_of_xyz_order_are_an_error(release_copy):
    path = edit_line(rotated_file(release_copy), 1, lambda line: line.replace("X02 Y02 Z02", "Y02 X02 Z02"))
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:2: coordinate labels 4-6 for marker CH2 are "
                                                          "'Y02 X02 Z02'; expected X, Y, Z")):
        read_marker_file(path)


def test_labels_of_one_marker_with_different_numbers_are_an_error(release_copy):
    path = edit_line(rotated_file(release_copy), 1, lambda line: line.replace("Z53", "Z54"))
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:2: coordinate labels 157-159 for marker Mou8")):
        read_marker_file(path)


def test_wrong_label_count_is_an_error(release_copy):
    path = edit_line(rotated_file(release_copy), 1, lambda line: line.rsplit(" ", 3)[0])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:2: expected 165 coordinate labels") + ".*found 162"):
        read_marker_file(path)


def test_truncated_last_row_is_a_counted_warning_and_the_streams_are_trimmed(release_copy):
    path = rotated_file(release_copy)
    text = path.read_text()
    path.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 300])     # last row cut, no newline
    with pytest.warns(TruncatedRowWarning, match=re.escape(f"{path}:235: skipped 1 truncated final row")):
        times, xyz = opened(release_copy).markers(F000)
    assert len(xyz) == 232
    head = head_file(release_copy)
    with pytest.warns(FrameCountWarning, match=re.escape(f"{path}: 232 frames, 1 fewer than {head}")):
        assert common_length(F000, {path: 232, head: 233}) == 232


def test_a_real_frame_mismatch_names_the_short_file(release_copy):
    rotated, head = rotated_file(release_copy), head_file(release_copy)
    with pytest.raises(CorpusFormatError, match=re.escape(f"{head}: 223 frames, but {rotated} has 233")):
        common_length(F000, {rotated: 233, head: 223})


def test_transcription_line_without_timestamp_is_counted_with_file_and_line(release_copy):
    path = release_copy / "Session1" / "dialog" / "transcriptions" / "Ses01F_impro01.txt"
    edit_line(path, 0, lambda line: "Ses01F_impro01_F000: Excuse me.")
    with pytest.warns(IndexWarning, match="problem"):
        corpus = open_corpus(release_copy)
    [problem] = [p for p in corpus.problems if p.path == str(path)]
    assert (problem.severity, problem.line) == ("warning", 1)
    assert "Ses01F_impro01_F000 has no [start-end] timestamp; text kept" in problem.message
    assert corpus.utterance(F000).transcript == "Excuse me."


def test_transcription_line_naming_an_utterance_in_another_form_is_reported_and_its_text_left_empty(release_copy):
    path = release_copy / "Session1" / "dialog" / "transcriptions" / "Ses01F_impro01.txt"
    edit_line(path, 0, lambda line: "Ses01F_impro01_F000 (6.29 to 8.23) Excuse me.")
    corpus = opened(release_copy)
    assert corpus.utterance(F000).transcript == ""
    assert [str(p) for p in corpus.problems if p.path == str(path)] == [
        f"warning: {path}:1: expected 'utterance [start-end]: text', found 'Ses01F_impro01_F000 (6.29 to 8.23) Excuse me.'; "
        "the transcription of Ses01F_impro01_F000 is left empty"]


def test_empty_wav_says_it_is_empty(release_root):
    path = wav_file(release_root, "Ses01F_impro01_F002")
    assert path.stat().st_size == 0
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}: the wav file is empty (0 bytes)")):
        opened(release_root).audio_info("Ses01F_impro01_F002")


def pcm_header(tag=1, channels=1, rate=16000, bits=16, n_bytes=320):
    block = channels * bits // 8
    return (b"RIFF" + struct.pack("<I", 36 + n_bytes) + b"WAVEfmt " + struct.pack(
        "<IHHIIHH", 16, tag, channels, rate, rate * block, block, bits) + b"data" + struct.pack("<I", n_bytes))


@pytest.mark.parametrize("data, message", [
    (pcm_header(tag=3, bits=32) + bytes(320), "WAV format tag 3 (IEEE float) is not PCM"),
    (pcm_header(tag=0x55) + bytes(320), "WAV format tag 85 (MP3) is not PCM"),
    (pcm_header(channels=2) + bytes(320), "2 channels; sentence wavs of the release are mono"),
    (b"ID3\x03\x00" + bytes(100), "not a RIFF/WAVE file (starts with b'ID3"),
    (pcm_header(n_bytes=32000) + bytes(320), "the data chunk declares 32000 bytes but the file holds 320"),
    (b"RIFF" + struct.pack("<I", 4) + b"WAVE", "no 'fmt ' chunk"),
])
def test_unusable_wavs_say_why(tmp_path, data, message):
    path = tmp_path / "x.wav"
    path.write_bytes(data)
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}: {message}")):
        read_wav_info(path)


def test_other_sample_rates_are_read_with_their_rate(tmp_path):
    path = tmp_path / "x.wav"
    path.write_bytes(pcm_header(rate=48000, n_bytes=9600) + bytes(9600))
    info = read_wav_info(path)
    assert (info.sample_rate, info.n_frames, info.duration) == (48000, 4800, 0.1)


def test_fixture_wav_writer_matches_the_reader(tmp_path):
    path = tmp_path / "x.wav"
    path.write_bytes(wav_bytes(0.5))
    assert read_wav_info(path).n_frames == 8000


def test_a_mocap_hand_file_of_hand_markers_is_not_used(release_copy):
    hand = rotated_file(release_copy).parents[2] / "MOCAP_hand" / "Ses01F_impro01" / f"{F000}.txt"
    hand.parent.mkdir(parents=True)
    hand.write_text("Frame# Time RHAND1 RHAND2\nX01 Y01 Z01 X02 Y02 Z02\n755 0.00521 1 2 3 4 5 6\n")
    corpus = opened(release_copy)
    assert corpus.has_raw_face_markers(F000) is False
    assert hand not in corpus.source_files(corpus.utterance(F000))


def test_head_column_names_may_be_on_the_second_header_line(release_copy):
    path = head_file(release_copy)
    edit_line(path, 0, lambda line: "MOCAP_head Ses01F_impro01_F000")
    before = opened(release_copy).head(F000)
    assert before.shape == (233, 6) and before[0, 1] == -1.25
    edit_line(path, 1, lambda line: "Frame# Time pitch roll yawn tra_x tra_y tra_z")
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:1: header should start with 'Frame# Time'")):
        opened(release_copy).head(F000)


@pytest.mark.parametrize("second", ["", "\t", "   "])
def test_a_blank_second_header_line_of_a_head_file_is_that_header_line(release_copy, second):
    """The line after the column names is not checked (descriptions of the release differ on what it holds):
    blank, it is still a header line, not a blank line inside the data."""
    path = head_file(release_copy)
    before = opened(release_copy).head(F000)
    edit_line(path, 1, lambda line: second)
    np.testing.assert_array_equal(opened(release_copy).head(F000), before)
