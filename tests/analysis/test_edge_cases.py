"""#17's edge cases: analyses not computed say why (with rows), straight-lining needs enough ratings, the ICC
uses the complete block, a stimulus answered twice is flagged."""
import numpy as np
import pandas as pd
import pytest

from evalsite.analysis.agreement import agreement, complete_block, icc_two_way
from evalsite.analysis.ratings import matched
from evalsite.analysis.report import analyze, statements
from evalsite.analysis.screening import ScreeningRules, screen_raters
from evalsite.analysis.tables import clean_ratings

from .conftest import simulate


def test_mismatch_not_computed_says_why_and_counts_rows():
    ratings, _ = simulate(raters=4, speakers=2, sentences_per_speaker=2, seed=3)
    # Every mismatched version moves to an item that was never shown matched: no item has both.
    ratings.loc[ratings["mismatched"], "sentence"] = "orphan-" + ratings.loc[ratings["mismatched"], "sentence"]
    n_mismatched = int(ratings["mismatched"].sum())
    results = analyze(ratings, None, n_boot=20)
    why = results["all_raters"]["ratings"]["not_computed"]["mismatch"]
    assert why["n_rows"] == n_mismatched and "no item has both matched and mismatched" in why["reason"]
    assert "mismatch" not in results["all_raters"]["ratings"]
    assert any(s.startswith("Not computed: ratings mismatch (") and f"{n_mismatched} rows" in s
               for s in statements(results["all_raters"], results["meta"]))


def test_too_few_raters_lists_every_analysis_as_not_computed():
    ratings, _ = simulate(raters=1, speakers=1, sentences_per_speaker=2, seed=1)
    r = analyze(ratings, None, n_boot=20)["all_raters"]["ratings"]
    assert {"anova", "tukey", "mixed_model", "agreement", "mismatch"} <= set(r["not_computed"])
    assert r["not_computed"]["anova"]["n_rows"] == r["n_ratings"] and "1 rater(s)" in r["not_computed"]["anova"]["reason"]


def single_rating_rater():
    ratings, _ = simulate(raters=5, speakers=2, sentences_per_speaker=2, seed=4)
    ratings = ratings[~ratings["mismatched"]]
    lone = ratings[ratings.rater == "r00"].iloc[[0]].assign(rater="late", stimulus="late-1")
    return clean_ratings(pd.concat([ratings, lone], ignore_index=True))


def test_a_rater_with_one_rating_is_not_straight_lining():
    table = screen_raters(single_rating_rater()).set_index("rater")
    assert not table.loc["late", "excluded"] and np.isnan(table.loc["late", "score_sd"])
    flat = single_rating_rater()
    flat.loc[flat.rater == "r01", "score"] = 2.0
    table = screen_raters(flat, rules=ScreeningRules(min_ratings_for_sd=5)).set_index("rater")
    assert table.loc["r01", "reasons"] == "straight-lining"  # 32 equal ratings still are


def test_icc_uses_the_complete_block_not_one_target():
    data = matched(single_rating_rater())
    result = agreement(data)
    # Without the lone rater every one of the 32 stimuli is complete; with it, only 1 would be.
    assert (result["n_targets"], result["n_targets_complete"], result["k_judges"]) == (32, 32, 5)
    assert result["raters_dropped"] == 1 and result["targets_dropped"] == 0
    five = data[data.rater != "late"].pivot_table(index="rater", columns=["item", "condition"], values="score")
    assert result["icc2_1"] == pytest.approx(icc_two_way(five.to_numpy().T)["icc2_1"], rel=1e-12)


def test_complete_block_drops_a_sparse_target_before_raters():
    table = pd.DataFrame(np.arange(12.0).reshape(3, 4), index=["a", "b", "c"])
    table.iloc[0, 3] = table.iloc[1, 3] = np.nan  # target 3 seen by one rater of three
    block, raters, targets = complete_block(table)
    assert block.shape == (3, 3) and (raters, targets) == (0, 1)


def test_a_stimulus_rated_twice_outside_a_repeat_check_is_flagged():
    ratings = single_rating_rater()
    again = ratings[ratings.rater == "r02"].iloc[[3]].assign(score=0.5)  # same stimulus, another answer
    table = screen_raters(pd.concat([ratings, again], ignore_index=True)).set_index("rater")
    assert table.loc["r02", "repeated_stimuli"] == 1 and table["repeated_stimuli"].drop("r02").eq(0).all()
    check = again.assign(attention_check="repeat", attention_passed=True)
    table = screen_raters(pd.concat([ratings, check], ignore_index=True)).set_index("rater")
    assert table.loc["r02", "repeated_stimuli"] == 0  # a repeat check is meant to repeat


def test_a_condition_without_ratings_is_said_to_be_left_out_not_just_missing():
    """Every other condition's numbers stand; the absent one is named under not_computed (and in the
    report's statements), not silently missing from every table."""
    ratings, _ = simulate(raters=4, speakers=2, sentences_per_speaker=2, seed=3)
    names = list(dict.fromkeys(ratings["condition"]))
    kept = ratings[ratings["condition"] != names[-1]]
    results = analyze(kept, None, n_boot=20, conditions=names)
    r = results["all_raters"]["ratings"]
    assert r["not_computed"]["conditions_without_ratings"]["reason"] == \
        f"no ratings of {names[-1]}: left out of every analysis above"
    assert names[-1] not in set(r["summary"]["condition"]) and "anova" in r
    complete = analyze(ratings, None, n_boot=20, conditions=names)["all_raters"]["ratings"]
    assert "conditions_without_ratings" not in complete.get("not_computed", {})
