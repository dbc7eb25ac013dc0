"""evalsite.studies.studyfile: parsing with lines, validation, canonical dump, design hash, Markdown."""
import hashlib
import json
from pathlib import Path

import pytest

from evalsite.studies import studyfile
from evalsite.studies.studyfile import StudyFileError, load_text

PRESETS = Path(__file__).resolve().parents[2] / "evalsite" / "studies" / "presets"

MINIMAL = """\
study: voices
title: How natural is each voice?
kind: rating
design:
  stimulus_set: voices
  conditions:
  - {name: tts_a, display: System A}
  - name: natural
    display: Natural speech
    role: reference
  rating:
    scale: {min: 1, max: 5, step: 1, labels: [bad, excellent]}
"""


def problems(text):
    with pytest.raises(StudyFileError) as info:
        load_text(text, "my.yaml")
    return [(p.key, p.line, p.message) for p in info.value.problems]


def test_minimal_file_fills_every_default_and_keeps_the_conditions_in_order():
    spec = load_text(MINIMAL)
    assert (spec.slug, spec.kind, spec.stimulus_set, spec.seed) == ("voices", "rating", "voices", 0)
    assert spec.config["conditions"] == [
        {"name": "tts_a", "display": "System A", "order": 0, "role": ""},
        {"name": "natural", "display": "Natural speech", "order": 1, "role": "reference"},
    ]
    assert spec.config["scale"] == {"min": 1.0, "max": 5.0, "step": 1.0, "labels": ["bad", "excellent"], "ticks": []}
    assert spec.config["sessions"] == 2 and spec.config["items"] == [] and spec.completion_code is None


@pytest.mark.parametrize("edit, key, line, message", [
    (("    scale: {min: 1, max: 5,", "    scale: {min: 6, max: 5,"), "design.rating.scale.max", 12, "must be above min"),
    (("  conditions:", "  sesions: 3\n  conditions:"), "design.sesions", 6, "unknown key"),
    (("    role: reference", "    role: anchorr"), "design.conditions[1].role", 10, "must be one of reference"),
    (("kind: rating", "kind: ratings"), "kind", 3, "must be one of"),
    (("  stimulus_set: voices\n", ""), "design.stimulus_set", 4, "is required"),
    (("  rating:", "  preference:"), "design.preference", 11, "unknown key (this study's kind is rating)"),
    # the set's name becomes file names and URL parts (the upload once wrote ../../x.json outside MEDIA_ROOT)
    (("stimulus_set: voices", "stimulus_set: ../../../tmp/escaped"), "design.stimulus_set", 5, "not a stimulus set name"),
    (("stimulus_set: voices", "stimulus_set: My Voices"), "design.stimulus_set", 5, "lower-case letters"),
    (("stimulus_set: voices", "stimulus_set: " + "v" * 51), "design.stimulus_set", 5, "1-50 lower-case"),
    # bounded so that the slot's timedelta (and anything else computed from them) cannot overflow
    (("  rating:", "  rating:\n    stimuli_per_rater: 100001"), "design.rating.stimuli_per_rater", 12, "0..100000"),
    (("design:", "recruitment: {abandon_minutes: 1000000000000}\ndesign:"), "recruitment.abandon_minutes", 4,
     "0..525600"),
    # max - min overflowing to inf, or a slider of more positions than a float step can tell apart
    (("{min: 1, max: 5, step: 1,", "{min: -1.0e+308, max: 1.0e+308, step: 1,"), "design.rating.scale.min", 12,
     "must be in -1000000000.0..1000000000.0"),
    (("{min: 1, max: 5, step: 1,", "{min: 0, max: 100, step: 0.00001,"), "design.rating.scale.step", 12,
     "more than 1,000,000 positions"),
    # YAML's own types: the message names the fix, not "is required"
    (("  - {name: tts_a, display: System A}", "  - {name: yes, display: System A}"), "design.conditions[0].name", 7,
     "every condition needs a name (YAML reads an unquoted true, yes, no, on or off as true/false: put it in quotes)"),
    (("study: voices", "study: 2027-01-01"), "study", 1, "(YAML read 2027-01-01 as a date: put it in quotes)"),
    (("title: How natural is each voice?", "title: 3"), "title", 2, "(YAML read 3 as a number: put it in quotes)"),
    # a text in a language the site has no pages in would never be shown (a typo of de, say)
    (("kind: rating", "kind: rating\ntexts: {consent: {en: Agree, dee: Zustimmen}}"), "texts.consent.dee", 4,
     "this site has pages in en, de only"),
    (("kind: rating", "recruitment: {completion_url: 'https://x.example/" + "a" * 2001 + "'}\nkind: rating"),
     "recruitment.completion_url", 3, "at most 2000 characters"),
    # YAML 1.1 reads 1e-1 (no dot, no exponent sign) as text: the message names the spelling it reads
    (("{min: 1, max: 5, step: 1,", "{min: 1, max: 5, step: 1e-1,"), "design.rating.scale.step", 12,
     "got '1e-1' (YAML reads 1e-1 as text: write 1.0e-1)"),
    (("  rating:", "  sessions: 2e0\n  rating:"), "design.sessions", 11, "(YAML reads 2e0 as text: write 2)"),
    (("  rating:", "  rating:\n    stimuli_per_rater: '12'"), "design.rating.stimuli_per_rater", 12,
     "(it is in quotes, so YAML kept it as text)"),
    # stored, [] means every one; in a file it would read as "none" (it once silently meant all)
    (("  stimulus_set: voices\n", "  stimulus_set: voices\n  items: []\n"), "design.items", 6,
     "an empty list selects no items: write 'all'"),
    (("  conditions:\n  - {name: tts_a, display: System A}\n  - name: natural\n    display: Natural speech\n"
      "    role: reference\n", "  conditions: []\n"), "design.conditions", 6, "an empty list selects no conditions"),
])
def test_errors_name_the_key_and_its_line(edit, key, line, message):
    found = problems(MINIMAL.replace(*edit))
    assert [(k, n) for k, n, _ in found] == [(key, line)]
    assert message in found[0][2]


def test_several_problems_are_all_reported_and_the_message_names_file_and_line():
    text = MINIMAL.replace("title: How natural is each voice?\n", "").replace("max: 5", "max: 'five'")
    with pytest.raises(StudyFileError) as info:
        load_text(text, "my.yaml")
    assert {p.key for p in info.value.problems} == {"title", "design.rating.scale.max"}
    assert "my.yaml: line 11: design.rating.scale.max: must be a number, got 'five'" in str(info.value)


def test_duplicate_keys_and_broken_yaml_are_refused_with_lines():
    assert problems(MINIMAL + "title: again\n") == [("title", 13, "given twice (first on line 2)")]
    ((key, line, message),) = problems("study: x\ndesign: [unclosed\n")
    assert line == 3 and message.startswith("not valid YAML")
    assert problems("- a list\n") == [("", 1, "a study file is a YAML mapping (key: value lines)")]


def test_design_hash_is_sha256_of_the_canonical_design_json():
    spec = load_text(MINIMAL)
    design = studyfile.design_part("rating", spec.config, "voices", 0)
    expected = hashlib.sha256(json.dumps({"kind": "rating", "design": design}, sort_keys=True,
                                         separators=(",", ":")).encode()).hexdigest()
    assert spec.design_hash == expected
    # Texts, recruitment, key order and comments leave it alone; any design key changes it.
    other = MINIMAL.replace("title: How natural is each voice?", "title: Another title  # comment")
    other += "texts:\n  consent: I agree.\nrecruitment:\n  quota: 30\n"
    assert load_text(other).design_hash == spec.design_hash
    assert load_text(MINIMAL.replace("step: 1,", "step: 0.5,")).design_hash != spec.design_hash
    assert load_text(MINIMAL.replace("display: System A", "display: System B")).design_hash != spec.design_hash


def test_dump_is_canonical_and_a_second_round_trip_is_byte_identical():
    text = studyfile.dump(load_text(MINIMAL))
    assert text.startswith("study: voices\ntitle: How natural is each voice?\nkind: rating\ndesign:\n  stimulus_set: voices\n  seed: 0\n")
    assert "  - {name: natural, display: Natural speech, role: reference}\n" in text
    assert "      labels: [bad, excellent]\n" in text
    assert studyfile.dump(load_text(text)) == text


@pytest.mark.parametrize("name", ["paper-rating.yaml", "paper-preference.yaml"])
def test_presets_are_canonical_study_files(name):
    text = (PRESETS / name).read_text()
    assert studyfile.dump(load_text(text)) == text, (
        f"presets/{name} is not in canonical form (an option was added?); rewrite it with "
        f"manage.py load_study --canonical evalsite/studies/presets/{name}")


def test_codes_are_written_only_when_asked():
    spec = load_text(MINIMAL + "recruitment:\n  completion_code: C0DE-42\n  screenout_code: OUT-1\n")
    assert spec.completion_code == "C0DE-42"
    assert "C0DE-42" not in studyfile.dump(spec) and "OUT-1" not in studyfile.dump(spec)
    with_codes = studyfile.dump(spec, with_codes=True)
    assert "  completion_code: C0DE-42\n" in with_codes and "  screenout_code: OUT-1\n" in with_codes
    assert studyfile.dump(load_text(with_codes), with_codes=True) == with_codes


def test_markdown_is_rendered_with_raw_html_removed():
    html = studyfile.render_markdown("# x\n\nYou **agree**. <script>alert(1)</script> [link](javascript:alert(1)) "
                                     "<img src=x onerror=alert(1)> [ok](https://example.org)")
    assert "<strong>agree</strong>" in html
    assert "<script" not in html and "onerror" not in html and "javascript:" not in html and "<img" not in html
    assert '<a href="https://example.org" rel="noopener noreferrer">ok</a>' in html


def test_aliases_deep_nesting_tags_and_odd_keys_are_refused_with_lines():
    bomb = "study: x\na: &a [1, 1]\nb: &b [*a, *a]\nc: [*b, *b]\n"
    # The composer hands back the anchored node itself, so the line is the anchor's.
    assert ("b[0]", 2, "anchors and aliases (& and *) are not allowed") in problems(bomb)
    deep = "study: x\ndesign: " + "[" * 30 + "]" * 30 + "\n"
    assert any("nested more than 20 levels deep" in m for _, _, m in problems(deep))
    assert problems("study: !!python/object:os.system x\n")[0][1] == 1
    assert problems("study: x\n1: one\n") == [("", 2, "keys must be plain names, not '1'")]
    # a NUL (YAML's "\0" escape) was a DataError traceback on PostgreSQL and stored silently on SQLite
    assert ("title", 2, "contains a NUL character") in problems(MINIMAL.replace("title:", 'title: "a\\0b"\nx:', 1))
    assert ("", 2, "a key contains a NUL character") in problems('study: x\n"a\\0": 1\n')


def test_any_mangled_file_gives_a_spec_or_a_study_file_error():
    """Every line of a valid file replaced, in turn, by junk: never another exception."""
    junk = ["", "  x", "- 1", ": :", "design: 5", "  sessions: []", "  rating: {scale: 7}", "kind: 3",
            "    scale: {min: .nan, max: .inf}", "  conditions: [{}]", "\t", "'", "  seed: -1", "texts: [1]",
            "  items: {a: 1}", "recruitment: {completion_code: '!!'}", "  conditions: [a, a]", "design: ~"]
    lines = MINIMAL.splitlines()
    outcomes = set()
    for i in range(len(lines)):
        for bad in junk:
            text = "\n".join(lines[:i] + [bad] + lines[i + 1:]) + "\n"
            try:
                load_text(text, "mangled.yaml")
                outcomes.add("ok")
            except StudyFileError as error:
                assert error.problems and all(p.message for p in error.problems)
                outcomes.add("error")
    assert outcomes == {"ok", "error"}
