"""manage.py dump_study SLUG: the study file back, byte for byte for the presets."""
from pathlib import Path

import pytest
from django.core.management import CommandError, call_command

from .factories import make_stimulus_set

PRESETS = Path(__file__).resolve().parents[2] / "evalsite" / "studies" / "presets"


@pytest.mark.parametrize("name", ["paper-rating", "paper-preference"])
def test_preset_round_trip_is_byte_identical(db, tmp_path, name, capsys):
    make_stimulus_set("paper")  # the name the presets use
    call_command("load_study", str(PRESETS / f"{name}.yaml"))
    out = tmp_path / "back.yaml"
    call_command("dump_study", name, "--out", str(out))
    assert out.read_bytes() == (PRESETS / f"{name}.yaml").read_bytes()
    capsys.readouterr()
    call_command("dump_study", name)
    assert capsys.readouterr().out == (PRESETS / f"{name}.yaml").read_text()


def test_codes_only_with_the_flag(db, capsys):
    from evalsite.studies.models import Study

    make_stimulus_set("paper")
    call_command("load_study", str(PRESETS / "paper-rating.yaml"))
    code = Study.objects.get(slug="paper-rating").completion_code
    capsys.readouterr()
    call_command("dump_study", "paper-rating")
    assert code not in capsys.readouterr().out
    call_command("dump_study", "paper-rating", "--with-codes")
    assert f"  completion_code: {code}\n" in capsys.readouterr().out


def test_unknown_slug_names_the_studies(db):
    with pytest.raises(CommandError, match="no study 'nope'"):
        call_command("dump_study", "nope")


OWN = """\
# Our pilot: two systems against the recording.
study: pilot
title: Pilot   # shown to nobody but staff
kind: rating
design:
  stimulus_set: small
  conditions: [original, jdbn3]
  sessions: 1
recruitment:
  quota: 20
"""


def test_a_loaded_file_comes_back_byte_for_byte_until_the_study_changes(db, tmp_path, capsys):
    from evalsite.studies.models import Study

    make_stimulus_set("small", speakers=2, sentences=2)
    (tmp_path / "pilot.yaml").write_text(OWN)
    call_command("load_study", str(tmp_path / "pilot.yaml"))
    capsys.readouterr()
    call_command("dump_study", "pilot")
    assert capsys.readouterr().out == OWN
    call_command("dump_study", "pilot", "--canonical")
    canonical = capsys.readouterr().out
    assert "# Our pilot" not in canonical and "  sessions: 1\n" in canonical and "  quota: 20\n" in canonical
    # --with-codes asks for the completion code, which this file does not hold: the canonical form has it.
    call_command("dump_study", "pilot", "--with-codes")
    assert f"completion_code: {Study.objects.get(slug='pilot').completion_code}" in capsys.readouterr().out
    Study.objects.filter(slug="pilot").update(title="Renamed in the admin")
    call_command("dump_study", "pilot")
    out = capsys.readouterr().out
    assert "title: Renamed in the admin\n" in out and "# Our pilot" not in out


def test_an_out_path_that_cannot_be_written_is_named_not_a_traceback(db, tmp_path):
    make_stimulus_set("paper")
    call_command("load_study", str(PRESETS / "paper-rating.yaml"))
    (tmp_path / "file").write_text("x")
    with pytest.raises(CommandError, match=f"--out {tmp_path / 'file' / 'x.yaml'}: cannot write there"):
        call_command("dump_study", "paper-rating", "--out", str(tmp_path / "file" / "x.yaml"))
