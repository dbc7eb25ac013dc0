"""manage.py export_study: the tidy table to a file or standard output."""
import json

import pandas as pd
import pytest
from django.core.management import CommandError, call_command

from evalsite.studies.export import PLAYBACK_COLUMNS, RATING_COLUMNS, ratings_frame
from evalsite.studies.simulate import simulate

from .factories import make_study


def test_writes_csv_and_json(small_set, tmp_path, capsys):
    study = make_study(small_set)
    simulate(study, 1, seed=3)
    call_command("export_study", study.slug, "--out", str(tmp_path / "t.csv"))
    frame = pd.read_csv(tmp_path / "t.csv")
    assert list(frame.columns) == RATING_COLUMNS + PLAYBACK_COLUMNS
    expected = ratings_frame(study)
    assert list(frame.score.round(6)) == list(expected.score.round(6))
    call_command("export_study", study.slug, "--format", "json", "--no-playback")
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == len(expected) and list(rows[0]) == RATING_COLUMNS


def test_unknown_study_lists_the_known_ones(small_set):
    make_study(small_set, slug="known")
    with pytest.raises(CommandError, match="no study 'nope' \\(known: known\\)"):
        call_command("export_study", "nope")


def test_design_writes_kind_hash_and_conditions(small_set, tmp_path):
    study = make_study(small_set, conditions=[{"name": "original", "display": "Real"}, "jdbn3"])
    out = tmp_path / "design.json"
    call_command("export_study", study.slug, "--design", "--out", str(out))
    design = json.loads(out.read_text())
    assert design["kind"] == "rating" and len(design["design_hash"]) == 64
    assert design["conditions"] == [{"name": "original", "display": "Real", "order": 0, "role": ""},
                                    {"name": "jdbn3", "display": "jdbn3", "order": 1, "role": ""}]


@pytest.mark.parametrize("args", [[], ["--design"], ["--approvals"]])
def test_an_out_path_that_cannot_be_written_is_named_not_a_traceback(small_set, tmp_path, args):
    study = make_study(small_set)
    (tmp_path / "taken").mkdir()
    with pytest.raises(CommandError, match=f"--out {tmp_path / 'taken'}: cannot write there \\(Is a directory\\)"):
        call_command("export_study", study.slug, *args, "--out", str(tmp_path / "taken"))
    assert list((tmp_path / "taken").iterdir()) == [] and list(tmp_path.iterdir()) == [tmp_path / "taken"]
    (tmp_path / "file").write_text("x")
    with pytest.raises(CommandError, match=f"--out {tmp_path / 'file' / 't.csv'}: cannot write there"):
        call_command("export_study", study.slug, *args, "--out", str(tmp_path / "file" / "t.csv"))
    call_command("export_study", study.slug, *args, "--out", str(tmp_path / "new" / "t.csv"))  # folders are made
    assert (tmp_path / "new" / "t.csv").is_file()
