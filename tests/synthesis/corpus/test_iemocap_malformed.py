"""Every malformed input gets a clear error naming the file and line, or a counted, documented skip."""
import re

import numpy as np
import pytest

from synthesis.corpus import CorpusFormatError, open_corpus
from synthesis.corpus.iemocap import IndexWarning, MissingFileWarning
from synthesis.corpus.mocap_format import TruncatedRowWarning

from .conftest import DIALOG, UTT, sentence_file


def rewrite(path, edit):
    lines = path.read_text().split("\n")
    path.write_text("\n".join(edit(lines)))
    return path


def markers_of(root):
    return open_corpus(root).markers(UTT)


def test_truncated_final_row_is_skipped_with_a_warning(mini_copy):
    path = sentence_file(mini_copy, "MOCAP_rotated")
    text = path.read_text()
    path.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 40])   # last row cut mid-way, no newline
    with pytest.warns(TruncatedRowWarning, match=re.escape(f"{path}:5: skipped 1 truncated final row")):
        times, xyz = markers_of(mini_copy)
    assert len(times) == 2 and xyz.shape == (2, 55, 3)


def test_short_row_inside_the_file_is_an_error(mini_copy):
    path = rewrite(sentence_file(mini_copy, "MOCAP_rotated"), lambda ls: ls[:3] + [ls[3].rsplit(" ", 3)[0]] + ls[4:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:4: expected 167 columns") + ".*found 164"):
        markers_of(mini_copy)


def test_extra_column_is_an_error(mini_copy):
    path = rewrite(sentence_file(mini_copy, "MOCAP_rotated"), lambda ls: ls[:4] + [ls[4] + " 1.0"] + ls[5:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:5: expected 167 columns") + ".*found 168"):
        markers_of(mini_copy)


def test_non_numeric_field_names_line_and_column(mini_copy):
    def corrupt(lines):
        tokens = lines[2].split(" ")
        tokens[2 + 25 * 3 + 1] = "abc"            # MNOSE y
        return lines[:2] + [" ".join(tokens)] + lines[3:]
    path = rewrite(sentence_file(mini_copy, "MOCAP_rotated"), corrupt)
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:3: non-numeric value 'abc' in column 79 (MNOSE.y)")):
        markers_of(mini_copy)


def test_missing_header_is_an_error(mini_copy):
    path = rewrite(sentence_file(mini_copy, "MOCAP_rotated"), lambda ls: ls[2:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:1: missing header")):
        markers_of(mini_copy)


def test_missing_coordinate_label_row_is_an_error(mini_copy):
    path = rewrite(sentence_file(mini_copy, "MOCAP_rotated"), lambda ls: ls[:1] + ls[2:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:2: missing the coordinate-label header row")):
        markers_of(mini_copy)


def test_wrong_marker_names_are_an_error(mini_copy):
    path = rewrite(sentence_file(mini_copy, "MOCAP_rotated"), lambda ls: [ls[0].replace("MNOSE", "NOSE")] + ls[1:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:1: unexpected marker names") +
                       ".*name 26 is 'NOSE', expected 'MNOSE'"):
        markers_of(mini_copy)


def test_head_file_with_wrong_columns_is_an_error(mini_copy):
    path = rewrite(sentence_file(mini_copy, "MOCAP_head"), lambda ls: [ls[0].replace("roll", "rol")] + ls[1:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:1: unexpected head column names")):
        open_corpus(mini_copy).head(UTT)


def test_time_that_does_not_increase_is_an_error(mini_copy):
    path = rewrite(sentence_file(mini_copy, "MOCAP_head"), lambda ls: ls[:2] + [ls[2].replace(" 0.0166 ", " 0.0083 ")] + ls[3:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:3: time 0.0083 does not increase")):
        open_corpus(mini_copy).head(UTT)


def test_wrong_frame_rate_is_an_error(mini_copy):
    def slow(lines):
        return [lines[0]] + [l.replace(" 0.0166 ", " 0.0333 ").replace(" 0.0249 ", " 0.0500 ") for l in lines[1:]]
    path = rewrite(sentence_file(mini_copy, "MOCAP_head"), slow)
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}: median frame step") + ".*120 fps"):
        open_corpus(mini_copy).head(UTT)


def test_audio_and_motion_of_different_lengths_is_an_error(mini_copy):
    corpus = open_corpus(mini_copy)
    wav = sentence_file(mini_copy, "wav", suffix=".wav")
    with pytest.raises(CorpusFormatError, match=re.escape(f"{wav}: lasts 0.025 s, but ") + ".*has 40 frames"):
        corpus.check_alignment(UTT, 40)


def test_missing_motion_file_is_skipped_in_listings_and_an_error_when_read(mini_copy):
    path = sentence_file(mini_copy, "MOCAP_rotated")
    path.unlink()
    corpus = open_corpus(mini_copy)
    with pytest.warns(MissingFileWarning, match=r"skipped 1 utterance\(s\) with missing files, first .*" + re.escape(path.name)):
        ids = [u.id for u in corpus.utterances()]
    assert UTT not in ids and len(ids) == 2
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}: file is missing")):
        corpus.markers(UTT)


def test_missing_wav_is_an_error_when_read(mini_copy):
    wav = sentence_file(mini_copy, "wav", suffix=".wav")
    wav.unlink()
    with pytest.raises(CorpusFormatError, match=re.escape(f"{wav}: file is missing")):
        open_corpus(mini_copy).audio_duration(UTT)


def emo_file(root):
    return root / "Session1" / "dialog" / "EmoEvaluation" / f"{DIALOG}.txt"


def test_emo_evaluation_line_with_spaces_instead_of_tabs_is_an_error(mini_copy):
    path = rewrite(emo_file(mini_copy), lambda ls: ls[:2] + [ls[2].replace("\t", " ")] + ls[3:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:3: not a turn line")):
        open_corpus(mini_copy)


def test_unknown_emotion_code_is_an_error(mini_copy):
    path = rewrite(emo_file(mini_copy), lambda ls: ls[:2] + [ls[2].replace("\tneu\t", "\tjoy\t")] + ls[3:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:3: unknown emotion code 'joy'")):
        open_corpus(mini_copy)


def test_utterance_of_another_dialog_is_an_error(mini_copy):
    path = rewrite(emo_file(mini_copy), lambda ls: ls[:2] + [ls[2].replace("impro01_F000", "impro02_F000")] + ls[3:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:3: utterance Ses01F_impro02_F000 does not belong")):
        open_corpus(mini_copy)


@pytest.mark.parametrize("content", ["", "% a header line only\n"])
def test_an_emo_evaluation_file_without_turns_is_an_error_not_a_dialog_dropped(mini_copy, content):
    path = emo_file(mini_copy)
    path.write_text(content)
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}: no turn lines")):
        open_corpus(mini_copy)


def test_a_byte_order_mark_does_not_hide_the_first_turn(mini_copy):
    before = len(open_corpus(mini_copy).utterances())
    path = emo_file(mini_copy)
    turns = [line for line in path.read_text().split("\n") if line.startswith("[")]
    path.write_text("\ufeff" + "\n".join(turns) + "\n", encoding="utf-8")
    assert len(open_corpus(mini_copy).utterances()) == before


def test_a_turn_whose_values_overflow_a_float_is_an_error(mini_copy):
    path = rewrite(emo_file(mini_copy), lambda ls: ls[:2] + [re.sub(r"\[(-?[\d.]+), ", "[1" + "0" * 400 + ", ", ls[2])]
                   + ls[3:])
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}:3: a time or a [V, A, D] value is out of range")):
        open_corpus(mini_copy)


@pytest.mark.parametrize("folder", ["EmoEvaluation", "transcriptions"])
def test_a_folder_where_a_dialog_file_belongs_is_an_error(mini_copy, folder):
    path = mini_copy / "Session1" / "dialog" / folder / f"{DIALOG}.txt"
    path.unlink()
    path.mkdir()
    with pytest.raises(CorpusFormatError, match=re.escape(f"{path}: not a file")):
        open_corpus(mini_copy)


def transcription(root):
    return root / "Session1" / "dialog" / "transcriptions" / f"{DIALOG}.txt"


@pytest.mark.parametrize("edit", [lambda line: line.replace("]: ", "] "), lambda line: line.replace("-", " - ", 1)])
def test_transcription_lines_written_loosely_keep_their_text(mini_copy, edit):
    """A missing colon or spaces around the dash (public parsers allow both) read as the release's form."""
    path = transcription(mini_copy)
    before = open_corpus(mini_copy).utterance(UTT).transcript
    rewrite(path, lambda ls: [edit(ls[0])] + ls[1:])
    corpus = open_corpus(mini_copy)
    assert corpus.utterance(UTT).transcript == before == "Excuse me." and corpus.problems == []


def test_a_transcription_line_not_understood_is_a_counted_warning_not_an_unusable_corpus(mini_copy):
    """No feature or stimulus reads the transcriptions: a line naming an utterance in another form leaves
    that text empty and is reported with file and line."""
    path = transcription(mini_copy)
    rewrite(path, lambda ls: [ls[0].replace("[", "(").replace("]", ")")] + ls[1:])
    with pytest.warns(IndexWarning):
        corpus = open_corpus(mini_copy)
    assert corpus.utterance(UTT).transcript == ""
    assert [(p.path, p.line) for p in corpus.problems] == [(str(path), 1)]
    assert f"{UTT} is left empty" in corpus.problems[0].message and "expected 'utterance [start-end]: text'" in \
        corpus.problems[0].message


def test_a_transcription_that_is_not_utf8_is_read_as_windows_1252_and_reported(mini_copy):
    path = transcription(mini_copy)
    lines = path.read_text().split("\n")
    lines[0] = lines[0].replace("Excuse me.", "Excuse me, caf\u00e9 \u2019")
    path.write_bytes("\n".join(lines).encode("cp1252"))
    with pytest.warns(IndexWarning):
        corpus = open_corpus(mini_copy)
    assert corpus.utterance(UTT).transcript == "Excuse me, caf\u00e9 \u2019"
    assert [(p.line, p.message) for p in corpus.problems] == [(1, "not UTF-8; read as Windows-1252 (check its "
                                                                   "non-ASCII text)")]


def test_root_without_sessions_is_an_error(tmp_path):
    with pytest.raises(CorpusFormatError, match="no SessionN folders"):
        open_corpus(tmp_path)


def test_nan_values_are_kept_as_missing(mini_copy):
    _, xyz = markers_of(mini_copy)
    assert np.isnan(xyz).sum() == 3
