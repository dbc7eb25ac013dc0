"""manage.py analyze: CSV in, report out; bad input named by file, line and column."""
import json
import re

import pytest
from django.core.management import CommandError, call_command

from .conftest import simulate


@pytest.fixture
def csvs(tmp_path):
    ratings, prefs = simulate(raters=4, speakers=2, sentences_per_speaker=1, seed=8)
    ratings = ratings.assign(condition=ratings["condition"].map({"jdbn3": "jDBN-3", "original": "Original"})
                             .fillna(ratings["condition"]))  # display names, as another tool might write
    paths = tmp_path / "ratings.csv", tmp_path / "prefs.csv"
    ratings.to_csv(paths[0], index=False)
    prefs.to_csv(paths[1], index=False)
    return paths


def test_analyze_writes_the_report(csvs, tmp_path, capsys):
    out = tmp_path / "out"
    call_command("analyze", "--ratings", str(csvs[0]), "--preferences", str(csvs[1]), "--out", str(out),
                 "--seed", "4", "--bootstrap", "50", "--label", "synthetic corpus cmd-test", "--exclude-screened")
    assert f"wrote {out / 'report.html'}" in capsys.readouterr().out
    results = json.loads((out / "results.json").read_text())
    assert results["meta"]["seed"] == 4
    assert results["meta"]["synthetic"] and results["meta"]["primary"] == "screened"
    assert results["all_raters"]["ratings"]["anova"]["df1"] == 7
    assert (out / "report.pdf").exists() and (out / "tables" / "all_raters_preferences.csv").exists()


def test_the_primary_rater_set_is_the_kinds_unless_asked(csvs, tmp_path):
    """The paper's kinds report every rater by default; --exclude-screened and --all-raters choose, not both."""
    common = ["--ratings", str(csvs[0]), "--bootstrap", "20"]
    call_command("analyze", *common, "--out", str(tmp_path / "a"))
    meta = json.loads((tmp_path / "a" / "results.json").read_text())["meta"]
    assert meta["primary"] == "all_raters" and "every rater" in meta["primary_reason"]
    assert f"({meta['primary_reason']})" in (tmp_path / "a" / "report.html").read_text()
    call_command("analyze", *common, "--out", str(tmp_path / "b"), "--all-raters")
    assert json.loads((tmp_path / "b" / "results.json").read_text())["meta"]["primary_reason"] == \
        "asked for (--all-raters)"
    with pytest.raises(CommandError, match="not allowed with argument"):
        call_command("analyze", *common, "--out", str(tmp_path / "c"), "--all-raters", "--exclude-screened")


def test_analyze_names_file_line_and_column(csvs, tmp_path):
    lines = csvs[0].read_text().splitlines()
    header = lines[0].split(",")
    row = lines[3].split(",")
    row[header.index("score")] = "lots"
    csvs[0].write_text("\n".join(lines[:3] + [",".join(row)] + lines[4:]) + "\n")
    with pytest.raises(CommandError, match=rf"{csvs[0]}, line 4, column 'score': 'lots' is not a number"):
        call_command("analyze", "--ratings", str(csvs[0]), "--out", str(tmp_path / "x"))
    csvs[1].write_text("rater,sentence,left,right\na,s,jdbn3,separate\n")
    with pytest.raises(CommandError, match=rf"{csvs[1]}, line 1, column 'chosen': missing required column"):
        call_command("analyze", "--preferences", str(csvs[1]), "--out", str(tmp_path / "x"))
    with pytest.raises(CommandError, match="give --ratings"):
        call_command("analyze", "--out", str(tmp_path / "x"))


def test_analyze_studies_from_the_database(db, tmp_path, capsys):
    from evalsite.studies.simulate import simulate as simulate_raters
    from tests.studies.factories import make_stimulus_set, make_study

    stimulus_set = make_stimulus_set("cmd-set", speakers=2, sentences=2)
    rating = make_study(stimulus_set, "rating", sessions=1)
    preference = make_study(stimulus_set, "preference", sessions=1, sentences=2)
    simulate_raters(rating, 2, seed=3)
    simulate_raters(preference, 2, seed=4)
    out = tmp_path / "db"
    call_command("analyze", "--study", rating.slug, "--study", preference.slug, "--out", str(out), "--bootstrap", "50")
    results = json.loads((out / "results.json").read_text())
    assert results["meta"]["synthetic"] is True
    assert "rating-study: synthetic corpus synthetic-test, 2 simulated raters" in results["meta"]["label"]
    raters = {row["rater"] for row in results["screening_table"]}
    assert raters == {"rating-study/r000", "rating-study/r001", "preference-study/r000", "preference-study/r001"}
    assert results["all_raters"]["preferences"]["n_raters"] == 2
    from evalsite.studies.studyfile import study_design_hash

    assert results["meta"]["design_hash"] == (f"{rating.slug}: {study_design_hash(rating)}; "
                                              f"{preference.slug}: {study_design_hash(preference)}")
    assert study_design_hash(rating) in (out / "report.html").read_text()
    with pytest.raises(CommandError, match="no such study: nope"):
        call_command("analyze", "--study", "nope", "--out", str(out))
    # a study without answers, analysed beside one with them, is named, not silently left out
    empty = make_study(stimulus_set, "preference", sessions=1, sentences=2, slug="empty-study")
    capsys.readouterr()
    call_command("analyze", "--study", rating.slug, "--study", empty.slug, "--out", str(tmp_path / "two"),
                 "--bootstrap", "50")
    assert "not computed: study empty-study: no answers yet" in capsys.readouterr().out


def test_duplicated_rows_refused_then_dropped_and_reported(csvs, tmp_path):
    import pandas as pd

    lines = csvs[0].read_text().splitlines()
    n_matched = int((~pd.read_csv(csvs[0])["mismatched"]).sum())
    csvs[0].write_text("\n".join(lines + lines[1:5]) + "\n")  # 4 rows repeated at the end
    first = len(lines) + 1
    with pytest.raises(CommandError, match=rf"4 exact duplicate row\(s\), first at line\(s\) {first}, {first + 1}"):
        call_command("analyze", "--ratings", str(csvs[0]), "--out", str(tmp_path / "x"), "--bootstrap", "20")
    out = tmp_path / "kept"
    call_command("analyze", "--ratings", str(csvs[0]), "--out", str(out), "--bootstrap", "20", "--drop-duplicates")
    results = json.loads((out / "results.json").read_text())
    assert results["meta"]["duplicates_dropped"]["ratings"]["count"] == 4
    assert results["all_raters"]["ratings"]["n_ratings"] == n_matched  # each row counted once
    assert "4 exact duplicate ratings row(s) dropped" in (out / "report.html").read_text()


def test_any_labels_with_a_conditions_file_and_the_printed_summary(tmp_path, capsys):
    import pandas as pd

    rows = [{"rater": f"p{r}", "item": f"u{i}", "condition": c, "score": (r + i + k) % 5 + 1, "trial_index": 3 * i + k}
            for r in range(3) for i in range(4) for k, c in enumerate(("Sys-B", "Sys-A", "Anchor"))]
    path = tmp_path / "acr.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    study = tmp_path / "study.yaml"
    study.write_text("study: own\ntitle: Own\nkind: acr\ndesign:\n  stimulus_set: own-set\n  conditions:\n"
                     "    - {name: Anchor, display: Low anchor, role: anchor}\n    - {name: Sys-A, display: System A}\n"
                     "    - {name: Sys-B, display: System B}\n")
    out = tmp_path / "out"
    call_command("analyze", "--ratings", str(path), "--conditions", str(study), "--out", str(out), "--bootstrap", "20")
    printed = capsys.readouterr().out
    results = json.loads((out / "results.json").read_text())
    assert [c["display"] for c in results["meta"]["conditions"]] == ["Low anchor", "System A", "System B"]
    assert [row["condition"] for row in results["all_raters"]["ratings"]["summary"]] == ["Anchor", "Sys-A", "Sys-B"]
    assert results["meta"]["score_range"] == [1.0, 5.0] and results["meta"]["kind"] == "acr"
    assert "computed (" in printed and "ratings.anova" in printed
    # no mismatch analysis exists for this study, so nothing is reported missing for it
    assert "mismatch" not in printed
    bad = pd.DataFrame(rows).assign(score=6)
    bad.to_csv(path, index=False)
    with pytest.raises(CommandError, match=r"acr.csv, line 2, column 'score': 6 is out of range \[1, 5\]"):
        call_command("analyze", "--ratings", str(path), "--conditions", str(study), "--out", str(out))


def test_the_summary_names_what_was_not_computed_and_why(tmp_path, capsys):
    ratings, _ = simulate(raters=3, speakers=2, sentences_per_speaker=1, seed=2)
    ratings.loc[ratings["mismatched"], "sentence"] = "elsewhere"
    path = tmp_path / "r.csv"
    ratings.to_csv(path, index=False)
    call_command("analyze", "--ratings", str(path), "--out", str(tmp_path / "o"), "--bootstrap", "20")
    n = int(ratings["mismatched"].sum())
    assert (f"not computed: ratings.mismatch: no item has both matched and mismatched jdbn3 ratings; the {n} "
            f"mismatched rows were left out ({n} rows)") in capsys.readouterr().out


@pytest.mark.parametrize("args, message", [
    (["--bootstrap", "0"], "--bootstrap: must be in 10..1000000, got 0"),
    (["--bootstrap", "-5"], "--bootstrap: must be in 10..1000000, got -5"),
    (["--seed", "-1"], "--seed: must be in 0..9223372036854775807, got -1"),
    (["--min-score-sd", "nan"], "--min-score-sd: must be a finite number in 0..inf, got 'nan'"),
    (["--max-playback-failure-rate", "1.5"], "--max-playback-failure-rate: must be a finite number in 0..1"),
    (["--score-range", "5", "1"], "--score-range 5 1: LOW must be below HIGH"),
])
def test_options_out_of_range_are_refused_before_anything_runs(csvs, tmp_path, args, message):
    out = tmp_path / "out"
    with pytest.raises(CommandError, match=re.escape(message)):
        call_command("analyze", "--ratings", str(csvs[0]), "--out", str(out), *args)
    assert not out.exists()


def test_an_out_path_that_is_a_file_and_bad_conditions_files_are_named(csvs, tmp_path):
    taken = tmp_path / "taken"
    taken.write_text("x")
    with pytest.raises(CommandError, match=re.escape(f"--out {taken}: is a file")):
        call_command("analyze", "--ratings", str(csvs[0]), "--out", str(taken))
    cases = {
        "design: 5\n": "expected a list of conditions or a study file with a design mapping",
        "[1, 2, {x: 1}]\n": "the list[0]: a condition is a name or a mapping with a name",
        "kind: rating\ndesign: {conditions: [a, yes]}\n": "design.conditions[1]: a condition is a name",
        "kind: rating\ndesign: {conditions: [a], rating: {scale: {min: abc, max: 5}}}\n":
            "design.rating.scale: min and max must be numbers",
    }
    for i, (text, message) in enumerate(cases.items()):
        path = tmp_path / f"c{i}.yaml"
        path.write_text(text)
        with pytest.raises(CommandError, match=re.escape(f"--conditions {path}: {message}")):
            call_command("analyze", "--ratings", str(csvs[0]), "--conditions", str(path), "--out", str(tmp_path / "o"))
    with pytest.raises(CommandError, match=re.escape(f"--conditions {tmp_path}: cannot read it")):
        call_command("analyze", "--ratings", str(csvs[0]), "--conditions", str(tmp_path), "--out", str(tmp_path / "o"))


def test_a_study_file_that_takes_all_the_sets_conditions_gives_their_order_from_the_data(csvs, tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text("study: s\ntitle: S\nkind: rating\ndesign:\n  stimulus_set: s\n  conditions: all\n")
    out = tmp_path / "out"
    call_command("analyze", "--ratings", str(csvs[0]), "--conditions", str(study), "--out", str(out), "--bootstrap", "20")
    assert json.loads((out / "results.json").read_text())["meta"]["kind"] == "rating"
