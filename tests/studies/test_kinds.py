"""The seeded trial lists of the rating and preference kinds, on a paper-shaped set of 220 stimuli."""
from collections import Counter

import pytest

from evalsite.studies import kinds
from evalsite.studies.kinds.preference import PAPER_PAIRS

from .factories import paper_stimulus_dicts

PAPER = paper_stimulus_dicts()
NO_CHECKS = {"instructed_per_session": 0, "repeats": 0, "practice": 0}


def analysed(trials):
    return [t for t in trials if t.session > 0 and not t.attention_check]


def test_paper_set_shape():
    assert len(PAPER) == 220
    assert sum(s["mismatched"] for s in PAPER) == 20


def test_rating_preset_shows_every_stimulus_exactly_once_per_rater():
    for index in range(4):
        trials = kinds.build_trials("rating", PAPER, {}, 2012, index)
        counts = Counter(t.stimulus for t in analysed(trials))
        assert set(counts) == {s["id"] for s in PAPER}
        assert set(counts.values()) == {1}
        per_session = Counter(t.session for t in analysed(trials))
        assert per_session == {1: 110, 2: 110}


def test_mismatched_stimuli_are_interleaved_not_blocked():
    mismatched = {s["id"] for s in PAPER if s["mismatched"]}
    trials = analysed(kinds.build_trials("rating", PAPER, NO_CHECKS, 2012, 0))
    positions = [i for i, t in enumerate(trials) if t.stimulus in mismatched]
    assert len(positions) == 20
    assert {trials[i].session for i in positions} == {1, 2}
    # Not one block: the 20 positions spread over most of the list.
    assert positions[-1] - positions[0] > 100


def test_randomisation_reproducible_for_a_seed_and_different_between_raters():
    for kind in ("rating", "preference"):
        a = kinds.build_trials(kind, PAPER, {}, 7, 3)
        assert a == kinds.build_trials(kind, PAPER, {}, 7, 3)
        assert [t.stimulus or t.left for t in a] != [t.stimulus or t.left for t in kinds.build_trials(kind, PAPER, {}, 7, 4)]
        assert [t.stimulus or t.left for t in a] != [t.stimulus or t.left for t in kinds.build_trials(kind, PAPER, {}, 8, 3)]


def test_preference_preset_has_75_pairs_in_two_sessions():
    trials = analysed(kinds.build_trials("preference", PAPER, {}, 2012, 0))
    assert len(trials) == 75
    assert Counter(t.session for t in trials) == {1: 38, 2: 37}
    by_id = {s["id"]: s for s in PAPER}
    pairs = Counter(frozenset((by_id[t.left]["condition"], by_id[t.right]["condition"])) for t in trials)
    assert pairs == {frozenset(p): 25 for p in PAPER_PAIRS}
    for t in trials:
        assert by_id[t.left]["sentence"] == by_id[t.right]["sentence"]
        assert not by_id[t.left]["mismatched"] and not by_id[t.right]["mismatched"]


def test_left_right_balanced_per_pair_across_raters():
    by_id = {s["id"]: s for s in PAPER}
    first_left = Counter()
    for index in range(20):
        for t in analysed(kinds.build_trials("preference", PAPER, {}, 2012, index)):
            a, b = by_id[t.left], by_id[t.right]
            pair = next(p for p in PAPER_PAIRS if {a["condition"], b["condition"]} == set(p))
            first_left[(a["sentence"], tuple(pair))] += a["condition"] == pair[0]
    assert len(first_left) == 75
    assert set(first_left.values()) == {10}  # each pair left-first for exactly half of 20 raters
    # ...and within one rater the placement is random, not one fixed side.
    one = analysed(kinds.build_trials("preference", PAPER, {}, 2012, 0))
    first_on_left = sum(any(by_id[t.left]["condition"] == p[0] and by_id[t.right]["condition"] == p[1]
                            for p in PAPER_PAIRS) for t in one)
    assert 20 < first_on_left < 55


def test_attention_checks_are_inserted_and_repeat_follows_its_original():
    config = {"instructed_per_session": 2, "repeats": 1, "practice": 2}
    for kind in ("rating", "preference"):
        trials = kinds.build_trials(kind, PAPER, config, 5, 1)
        assert [t.session for t in trials[:2]] == [0, 0]
        instructed = [t for t in trials if t.attention_check == "instructed"]
        assert Counter(t.session for t in instructed) == {1: 2, 2: 2}
        for t in instructed:
            assert (t.instructed_score in (0.0, 5.0)) if kind == "rating" else (t.instructed_side in ("left", "right"))
        (repeat,) = [t for t in trials if t.attention_check == "repeat"]
        original = trials[repeat.repeat_of]
        assert trials.index(repeat) > repeat.repeat_of and not original.attention_check
        if kind == "rating":
            assert repeat.stimulus == original.stimulus
        else:
            assert (repeat.left, repeat.right) == (original.right, original.left)


def test_one_session_keeps_repeat_after_its_original():
    for seed in range(10):
        trials = kinds.build_trials("rating", PAPER[:16], {"sessions": 1, "repeats": 1}, seed, 0)
        (repeat,) = [t for t in trials if t.attention_check == "repeat"]
        assert trials.index(repeat) > repeat.repeat_of


def test_quota_subset_prefers_least_covered_stimuli():
    coverage = {s["id"]: 1 for s in PAPER[:200]}
    trials = analysed(kinds.build_trials("rating", PAPER, {"stimuli_per_rater": 20, **NO_CHECKS}, 1, 0, coverage))
    assert {t.stimulus for t in trials} == {s["id"] for s in PAPER[200:]}


def test_presets_adapt_to_a_small_set():
    small = paper_stimulus_dicts(speakers=2, sentences=1)
    trials = analysed(kinds.build_trials("preference", small, {}, 1, 0))
    assert len(trials) == 6  # 2 sentences x 3 pairs
    assert len(analysed(kinds.build_trials("rating", small, {}, 1, 0))) == len(small)


def test_unknown_option_is_refused_by_name():
    with pytest.raises(ValueError, match="sesions"):
        kinds.build_trials("rating", PAPER, {"sesions": 2}, 1, 0)


def test_too_few_stimuli_for_the_sessions_is_refused_clearly():
    with pytest.raises(ValueError, match="1 trial\\(s\\) cannot fill 2 sessions"):
        kinds.build_trials("rating", PAPER[:1], {}, 1, 0)


def test_registry_finds_both_kinds_and_names_the_known_ones():
    assert {"rating", "preference"} <= set(kinds.kind_names())
    assert kinds.get_kind("rating").template == "studies/rating_trial.html"
    with pytest.raises(kinds.UnknownKind, match="known kinds: .*preference.*rating"):
        kinds.get_kind("ratting")


def test_scale_sets_the_instructed_targets_and_the_answer_range():
    config = {"scale": {"min": 1, "max": 7, "step": 1, "labels": ["bad", "good"]}, "instructed_per_session": 3}
    trials = kinds.build_trials("rating", PAPER, config, 5, 0)
    assert {t.instructed_score for t in trials if t.attention_check == "instructed"} <= {1.0, 7.0}
    kind = kinds.get_kind("rating")
    full = kind.full_config(config)
    assert full["scale"] == {"min": 1.0, "max": 7.0, "step": 1.0, "labels": ["bad", "good"], "ticks": []}
    with pytest.raises(ValueError, match="score: must be a number from 1 to 7"):
        kind.clean_answer(None, {"score": 0.5}, full)
    with pytest.raises(kinds.OptionError, match="design.rating.scale.max: must be above min"):
        kind.full_config({"scale": {"min": 5, "max": 5}})


def test_a_score_of_minus_zero_is_stored_as_zero():
    """JSON allows -0.0; on a scale the sign means nothing, and it would show in replies and exports."""
    import math

    rating = kinds.get_kind("rating")
    full = rating.full_config({"scale": {"min": -1, "max": 1, "step": 0.5}})
    for value in (-0.0, 0.0, 0):
        score = rating.clean_answer(None, {"score": value}, full)["score"]
        assert score == 0.0 and math.copysign(1.0, score) == 1.0
    cmos = kinds.get_kind("cmos")
    answer = cmos.clean_answer(None, {"score": -0.0}, cmos.full_config({}))
    assert math.copysign(1.0, answer["score"]) == 1.0


def test_fixed_balance_puts_the_first_condition_left_and_fixed_order_keeps_item_order():
    by_id = {s["id"]: s for s in PAPER}
    trials = analysed(kinds.build_trials("preference", PAPER, {"balance": "fixed", "order": "fixed", **NO_CHECKS}, 1, 3))
    assert all([by_id[t.left]["condition"], by_id[t.right]["condition"]] in PAPER_PAIRS for t in trials)
    keys = [(by_id[t.left]["speaker"], by_id[t.left]["sentence"]) for t in trials]
    assert keys == sorted(keys)


def test_fixed_order_rates_item_by_item_in_the_condition_order():
    conditions = ["jdbn3", "original", "no_head"]
    small = [s for s in paper_stimulus_dicts(speakers=1, sentences=3, mismatched=False) if s["condition"] in conditions]
    trials = analysed(kinds.build_trials("rating", small, {"order": "fixed", "conditions": conditions,
                                                           "sessions": 1, **NO_CHECKS}, 1, 0))
    by_id = {s["id"]: s for s in small}
    shown = [(by_id[t.stimulus]["sentence"], by_id[t.stimulus]["condition"]) for t in trials]
    assert shown == [(f"Ses01F_utt{j:02d}", c) for j in range(3) for c in conditions]
