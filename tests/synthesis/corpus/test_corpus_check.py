"""`python -m synthesis corpus check`: counts, every problem with file/line and what is skipped, exit status."""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from synthesis.__main__ import main
from synthesis.corpus.base import MARKERS

from .release_fixture import n_frames


def run_check(root, capsys, *extra):
    code = main(["corpus", "check", "--corpus", str(root), *extra])
    out, err = capsys.readouterr()
    return code, out, err


def rotated(root, utt="Ses01F_impro01_F000"):
    return root / "Session1" / "sentences" / "MOCAP_rotated" / "Ses01F_impro01" / f"{utt}.txt"


def test_release_counts_problems_and_exit_status(release_root, capsys):
    code, out, err = run_check(release_root, capsys)
    assert code == 0
    lines = out.splitlines()
    assert lines[0] == f"IEMOCAP at {release_root}"
    assert lines[1].split() == ["session", "dialogs", "utterances", "with", "motion", "usable", "emotions"]
    assert lines[2].split() == ["1", "1", "5", "4", "3", "neu", "2", "ang", "1", "fru", "1", "xxx", "1"]
    assert lines[3].split() == ["5", "2", "4", "3", "2", "neu", "2", "hap", "1", "sad", "1"]
    assert "problems: 2 error(s), 2 warning(s)" in out
    empty = release_root / "Session1" / "sentences" / "wav" / "Ses01F_impro01" / "Ses01F_impro01_F002.wav"
    assert f"  error: {empty}: the wav file is empty (0 bytes); some copies of the release hold empty wavs " \
           "-> skipped: utterance Ses01F_impro01_F002" in out
    assert "Ses05M_script01_1b_M000.txt: file is missing" in out and "skipped: utterance Ses05M_script01_1b_M000" in out
    assert f"  warning: {rotated(release_root, 'Ses01F_impro01_F001')}: marker(s) LLID missing throughout -> " \
           "skipped: the FAPs that use them, for this utterance" in out
    assert "Ses05M_script01_1b: no motion folder of its own" in out
    assert lines[-1] == "usable: 5 of 7 utterances with motion pass (2 skipped)"


def test_progress_without_a_terminal_is_a_line_per_tenth(release_root, capsys):
    _, _, err = run_check(release_root, capsys)
    progress = [line for line in err.splitlines() if line.startswith(f"checking {release_root}: ")]
    assert progress[-1] == f"checking {release_root}: 9/9 (100 %)"
    assert len(progress) == 9 and len(set(progress)) == 9        # 9 utterances: each one is another tenth


def test_malformed_motion_files_are_listed_with_file_line_and_what_is_skipped(release_copy, capsys):
    path = rotated(release_copy)
    lines = path.read_text().split("\n")
    tokens = lines[10].split(" ")
    tokens[5] = "1.2.3"
    lines[10] = " ".join(tokens)
    path.write_text("\n".join(lines))
    gap = rotated(release_copy, "Ses01F_impro01_F003")
    lines = gap.read_text().split("\n")
    rbro1 = 2 + 3 * MARKERS.index("RBRO1")          # token of RBRO1.x in a row
    for i in range(2, 2 + 80):
        tokens = lines[i].split(" ")
        tokens[rbro1:rbro1 + 3] = ["NaN"] * 3
        lines[i] = " ".join(tokens)
    gap.write_text("\n".join(lines))
    truncated = rotated(release_copy, "Ses01F_impro01_F001")
    text = truncated.read_text()
    truncated.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 100])
    code, out, _ = run_check(release_copy, capsys)
    assert code == 0
    assert f"  error: {path}:11: non-numeric value '1.2.3' in column 6 (CH2.x) -> skipped: utterance " \
           "Ses01F_impro01_F000" in out
    assert f"  error: {gap}: marker RBRO1 (needed for the eyebrow stream) is missing for 80 frames (0.67 s) from " \
           "the utterance's frame 1 (line 3 of a MOCAP file); gaps up to 0.5 s are interpolated -> skipped: utterance Ses01F_impro01_F003 (features build " \
           "skips it)" in out
    last = n_frames(14.8872, 16.9175) + 2
    assert f"  warning: {truncated}:{last}: skipped 1 truncated final row" in out
    assert re.search(re.escape(f"  warning: {truncated}: {last - 3} frames, 1 fewer than ") + r".*trimmed", out)
    assert out.splitlines()[-1] == "usable: 3 of 7 utterances with motion pass (4 skipped)"


def test_marker_missing_from_all_neutral_material_is_reported_once_per_speaker(release_copy, capsys):
    path = rotated(release_copy)
    lines = path.read_text().split("\n")
    llid = 2 + 3 * MARKERS.index("LLID")
    for i in range(2, len(lines) - 1):
        tokens = lines[i].split(" ")
        tokens[llid:llid + 3] = ["NaN"] * 3
        lines[i] = " ".join(tokens)
    path.write_text("\n".join(lines))
    _, out, _ = run_check(release_copy, capsys)
    speaker_lines = [line for line in out.splitlines() if line.startswith("  warning: Ses01F: ")]
    assert speaker_lines == ["  warning: Ses01F: marker(s) LLID missing from all 2 neutral utterance(s) -> skipped: "
                             "the FAPs that use them for every utterance of the speaker"]


def test_unreadable_labels_make_the_corpus_unusable(release_copy, capsys):
    emo = release_copy / "Session1" / "dialog" / "EmoEvaluation" / "Ses01F_impro01.txt"
    emo.write_text(emo.read_text().replace("\tneu\t", "\tneutral\t", 1))
    code, out, _ = run_check(release_copy, capsys)
    assert code == 1
    assert f"  fatal: {emo}:3: unknown emotion code 'neutral'" in out and "-> skipped: the whole corpus" in out
    assert out.splitlines()[-1].startswith("NOT usable: 0 of 0")


def test_a_folder_without_sessions_is_not_usable(tmp_path, capsys):
    code, out, _ = run_check(tmp_path, capsys)
    assert code == 1 and "no SessionN folders" in out


def test_synthetic_corpus_passes_through_the_same_path(tiny_corpus, capsys):
    code, out, _ = run_check(tiny_corpus, capsys)
    assert code == 0
    assert "problems: 0 error(s), 0 warning(s)" in out
    assert out.splitlines()[-1] == "usable: 24 of 24 utterances with motion pass (0 skipped)"


def test_two_processes_give_the_same_report(release_root, capsys):
    _, single, _ = run_check(release_root, capsys)
    run = subprocess.run([sys.executable, "-m", "synthesis", "corpus", "check", "--corpus", str(release_root),
                          "--jobs", "2"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout == single


@pytest.mark.parametrize("command", [["features", "build", "--jobs", "1"], ["evaluate", "table1", "--out", "results"],
                                     ["features", "summary"]])
def test_commands_on_a_corpus_they_cannot_open_name_the_file_and_line_without_a_traceback(release_copy, tmp_path,
                                                                                         command):
    emo = release_copy / "Session1" / "dialog" / "EmoEvaluation" / "Ses01F_impro01.txt"
    lines = emo.read_text().split("\n")
    turn = next(i for i, line in enumerate(lines) if line.startswith("["))
    lines[turn] = lines[turn].replace("\t", " ")
    emo.write_text("\n".join(lines))
    env = {**os.environ, "VPL_VAR": str(tmp_path / "var"), "PYTHONPATH": str(Path(__file__).resolve().parents[3])}
    for corpus in (release_copy, tmp_path / "no-such-folder"):
        run = subprocess.run([sys.executable, "-m", "synthesis", *command[:2], "--corpus", str(corpus), *command[2:]],
                             capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
        assert run.returncode == 2 and "Traceback" not in run.stderr, run.stderr
        expected = f"{emo}:{turn + 1}: not a turn line" if corpus == release_copy else "corpus folder does not exist"
        assert run.stderr.startswith("error: ") and expected in run.stderr


def test_audio_and_motion_of_different_lengths_are_listed_under_the_wav(release_copy, capsys):
    import wave

    wav = release_copy / "Session1" / "sentences" / "wav" / "Ses01F_impro01" / "Ses01F_impro01_F000.wav"
    with wave.open(str(wav), "rb") as f:
        params, frames = f.getparams(), f.readframes(f.getnframes())
    with wave.open(str(wav), "wb") as f:
        f.setparams(params)
        f.writeframes(frames[: len(frames) - 2 * 16000 * 3 // 10])   # 0.3 s short
    _, out, _ = run_check(release_copy, capsys)
    assert re.search(re.escape(f"  error: {wav}: lasts ") + r"[\d.]+ s, but .*Ses01F_impro01_F000\.txt has \d+ frames", out)
