"""MPEG-4 .fap export: the format, and a lossless round trip of integer FAP values."""
import numpy as np
import pytest

from synthesis.render import read_fap_file, write_fap_file


def test_fap_file_round_trips_values_mask_fps_and_name(tmp_path):
    rng = np.random.default_rng(3)
    faps = rng.integers(-500, 500, size=(7, 68)).astype(float)
    mask = rng.random((7, 68)) < 0.5
    mask[:, :2] = False
    path = tmp_path / "u.fap"
    write_fap_file(path, faps, mask, 30, "utt_01")
    back, back_mask, fps, name = read_fap_file(path)
    np.testing.assert_array_equal(back_mask, mask)
    np.testing.assert_array_equal(back[mask], faps[mask])
    assert (back[~mask] == 0).all()
    assert fps == 30 and name == "utt_01"


def test_fap_file_layout(tmp_path):
    faps = np.zeros((2, 68))
    faps[:, 2] = [100.4, 200.6]     # open_jaw
    faps[:, 47] = [-3000, 3000]     # head_pitch
    mask = np.zeros((2, 68), bool)
    mask[:, [2, 47]] = True
    path = tmp_path / "u.fap"
    write_fap_file(path, faps, mask, 120, "demo")
    lines = path.read_text().splitlines()
    assert lines[0] == "2.1 demo 120 2"
    assert lines[1].split() == ["0", "0", "1"] + ["0"] * 44 + ["1"] + ["0"] * 20
    assert lines[2] == "0 100 -3000"
    assert lines[4] == "1 201 3000"
    assert len(lines) == 5


def test_names_with_spaces_are_refused(tmp_path):
    with pytest.raises(ValueError, match="white space"):
        write_fap_file(tmp_path / "u.fap", np.zeros((1, 68)), np.ones((1, 68), bool), 30, "two words")


def test_malformed_fap_file_errors_name_the_file_and_line(tmp_path):
    path = tmp_path / "bad.fap"
    path.write_text("2.1 x 30 1\n" + " ".join(["1"] * 3 + ["0"] * 65) + "\n0 1 2\n")
    with pytest.raises(ValueError, match=r"bad.fap:3: mask has 3 flags set but the line holds 2 values"):
        read_fap_file(path)
