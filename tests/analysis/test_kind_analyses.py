"""Per-kind analyses (#12): MUSHRA (BS.1534 post-screening, means with t intervals, Friedman + Wilcoxon/Holm),
CMOS (t interval, sign test), questionnaire summary, and the report sections they make."""
import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from statsmodels.stats.multitest import multipletests

from evalsite.analysis import cmos as cm, mushra as ms, questionnaire as qn
from evalsite.analysis.conditions import condition_set
from evalsite.analysis.report import build_report
from evalsite.analysis.tables import TableError, clean_cmos, clean_mushra

CONDITIONS = [{"name": "hidden_ref", "display": "Hidden reference", "role": "hidden_reference"},
              {"name": "anchor35", "display": "Anchor 3.5 kHz", "role": "anchor"},
              {"name": "sysA", "display": "System A"}, {"name": "sysB", "display": "System B"}]
# rater -> page -> scores for (hidden_ref, anchor35, sysA, sysB)
SCORES = {
    "p1": [[100, 20, 70, 60], [95, 25, 75, 55], [100, 15, 80, 65], [92, 30, 60, 50]],
    "p2": [[85, 30, 70, 70], [100, 20, 65, 60], [98, 10, 72, 58], [100, 20, 77, 66]],  # 1 of 4 pages < 90: 25%
    "p3": [[100, 35, 50, 62], [90, 22, 58, 61], [100, 28, 66, 40], [97, 18, 71, 52]],  # 90 is not below 90
    "p4": [[99, 12, 81, 49], [100, 27, 69, 63], [94, 31, 74, 57], [100, 16, 62, 45]],
}


def mushra_frame():
    rows = []
    for rater, pages in SCORES.items():
        for page, scores in enumerate(pages):
            for c, score in zip(CONDITIONS, scores):
                rows.append({"rater": rater, "trial_index": page, "item": f"item{page}", "condition": c["name"],
                             "role": c.get("role", ""), "score": score, "played": True})
    return pd.DataFrame(rows)


def test_bs1534_post_screening_hidden_reference():
    frame = clean_mushra(mushra_frame(), conditions=condition_set(CONDITIONS))
    table = ms.post_screening(frame, ["hidden_ref"]).set_index("rater")
    assert table.loc["p2", "reference_below"] == 1 and table.loc["p2", "share_below"] == 0.25
    assert list(table.index[table["excluded"]]) == ["p2"]
    assert table.loc["p3", "reference_below"] == 0  # 90 meets the threshold
    lenient = ms.post_screening(frame, ["hidden_ref"], ms.MushraScreening(reference_below=90, max_share=0.25))
    assert not lenient["excluded"].any()  # 25% is not more than 25%


def test_post_screening_excludes_raters_below_90_on_more_than_15_percent_of_items():
    # Worked by hand: r1 has 1 of 10 items below 90 (10%): kept; r2 has 2 of 10 (20%): excluded;
    # r3 has exactly 15% (3 of 20): kept, since the rule is "more than"; r4 rates 89.9 once in 6 (16.7%).
    rows = []
    for rater, hidden in {"r1": [100] * 9 + [85], "r2": [100] * 8 + [70, 89], "r3": [95] * 17 + [10, 20, 30],
                          "r4": [90] * 5 + [89.9]}.items():
        for i, score in enumerate(hidden):
            rows.append({"rater": rater, "trial_index": i, "condition": "href", "role": "hidden_reference",
                         "score": score})
            rows.append({"rater": rater, "trial_index": i, "condition": "anchor", "role": "anchor", "score": 5})
    verdict = ms.post_screening(pd.DataFrame(rows), ["href"]).set_index("rater")
    assert verdict.loc["r1", "reference_below"] == 1 and not verdict.loc["r1", "excluded"]
    assert verdict.loc["r2", "reference_below"] == 2 and verdict.loc["r2", "excluded"]
    assert verdict.loc["r3", "share_below"] == pytest.approx(0.15) and not verdict.loc["r3", "excluded"]
    assert verdict.loc["r4", "excluded"]
    loose = ms.post_screening(pd.DataFrame(rows), ["href"], ms.MushraScreening(reference_below=80, max_share=0.2))
    assert not loose.set_index("rater")["excluded"].any()


def test_post_screening_excludes_raters_scoring_the_mid_range_anchor_above_90_on_more_than_15_percent():
    # Worked by hand (BS.1534-3 4.1.2, the second rule): m1 scores the mid anchor above 90 on 1 of 10 items
    # (10%): kept; m2 on 2 of 10 (20%): excluded; m3 on exactly 3 of 20 (15%): kept; 90 itself is not above.
    rows = []
    for rater, mid in {"m1": [50] * 9 + [95], "m2": [50] * 8 + [91, 99], "m3": [60] * 17 + [92, 93, 94],
                       "m4": [90] * 6}.items():
        for i, score in enumerate(mid):
            rows.append({"rater": rater, "trial_index": i, "condition": "href", "role": "hidden_reference", "score": 100})
            rows.append({"rater": rater, "trial_index": i, "condition": "mid", "role": "mid_anchor", "score": score})
    verdict = ms.post_screening(pd.DataFrame(rows), ["href"], mid_anchor=["mid"]).set_index("rater")
    assert verdict["mid_anchor_items"].to_dict() == {"m1": 10, "m2": 10, "m3": 20, "m4": 6}
    assert verdict["mid_anchor_above"].to_dict() == {"m1": 1, "m2": 2, "m3": 3, "m4": 0}
    assert verdict["excluded"].to_dict() == {"m1": False, "m2": True, "m3": False, "m4": False}
    assert (verdict["reference_below"] == 0).all()
    without = ms.post_screening(pd.DataFrame(rows).assign(role=lambda f: f["role"].replace("mid_anchor", "anchor")),
                                ["href"])
    assert not without["excluded"].any() and (without["mid_anchor_items"] == 0).all()   # a plain anchor: no rule
    strict = ms.post_screening(pd.DataFrame(rows), ["href"], ms.MushraScreening(mid_anchor_above=55), ["mid"])
    assert strict.set_index("rater")["excluded"].to_dict() == {"m1": False, "m2": True, "m3": True, "m4": True}


def test_mushra_means_friedman_and_wilcoxon_holm():
    frame = clean_mushra(mushra_frame(), conditions=condition_set(CONDITIONS))
    names = condition_set(CONDITIONS).names
    means = ms.means(frame, conditions=names).set_index("condition")
    scores = frame.loc[frame.condition == "sysA", "score"].to_numpy()
    low, high = stats.t.interval(0.95, len(scores) - 1, loc=scores.mean(), scale=stats.sem(scores))
    assert (means.loc["sysA", "ci_low"], means.loc["sysA", "ci_high"]) == pytest.approx((low, high), rel=1e-12)
    within = ms.within(frame, conditions=names)
    per_rater = frame.groupby(["rater", "condition"])["score"].mean().unstack()[names]
    assert within["friedman"]["chi2"] == pytest.approx(
        stats.friedmanchisquare(*[per_rater[c] for c in names]).statistic, rel=1e-12)
    w = within["wilcoxon"]
    raw = [stats.wilcoxon(per_rater[b] - per_rater[a]).pvalue for a, b in zip(w["a"], w["b"])]
    assert w["p"].tolist() == pytest.approx(raw, rel=1e-12)
    assert w["p_holm"].tolist() == pytest.approx(multipletests(raw, method="holm")[1].tolist(), rel=1e-12)


def test_mushra_frame_errors_are_located():
    bad = mushra_frame()
    bad.loc[5, "score"] = 140
    with pytest.raises(TableError, match=r"mushra, row 6, column 'score': 140 is out of range \[0, 100\]"):
        clean_mushra(bad, conditions=condition_set(CONDITIONS))
    twice = pd.concat([mushra_frame(), mushra_frame().iloc[[0]].assign(score=50)], ignore_index=True)
    with pytest.raises(TableError, match="scored twice on the same page"):
        clean_mushra(twice, conditions=condition_set(CONDITIONS))


def cmos_frame():
    # score: how much better RIGHT is than LEFT. Pair (base, new): CMOS = new relative to base.
    rows = [("r1", "u1", "base", "new", 2), ("r1", "u2", "new", "base", -1), ("r2", "u1", "base", "new", 3),
            ("r2", "u2", "new", "base", 1), ("r3", "u1", "base", "new", 0), ("r3", "u2", "base", "new", 2)]
    return pd.DataFrame(rows, columns=["rater", "item", "left", "right", "score"]).assign(trial_index=range(6))


def test_cmos_orientation_interval_and_sign_test():
    frame = clean_cmos(cmos_frame())
    table = cm.cmos_table(frame, pairs=[("base", "new")]).iloc[0]
    values = np.array([2, 1, 3, -1, 0, 2])  # new relative to base: a (new, base) trial flips sign
    assert table["cmos"] == pytest.approx(values.mean())
    half = stats.t.ppf(0.975, 5) * values.std(ddof=1) / np.sqrt(6)
    assert (table["ci_low"], table["ci_high"]) == pytest.approx((values.mean() - half, values.mean() + half))
    assert (table["n_b_better"], table["n_a_better"], table["n_equal"]) == (4, 1, 1)
    assert table["sign_p"] == pytest.approx(12 / 32)  # 2 (C(5,4) + C(5,5)) / 2^5, worked by hand
    flipped = cm.cmos_table(frame, pairs=[("new", "base")]).iloc[0]
    assert flipped["cmos"] == pytest.approx(-values.mean()) and flipped["pair"] == "new-base"


def test_questionnaire_counts_and_numbers():
    frame = pd.DataFrame([
        {"rater": "r1", "questionnaire": "pre", "question": "age", "question_text": "Age band", "answer": "18-29",
         "value": None, "type": "single"},
        {"rater": "r2", "questionnaire": "pre", "question": "age", "question_text": "Age band", "answer": "30-39",
         "value": None, "type": "single"},
        {"rater": "r3", "questionnaire": "pre", "question": "age", "question_text": "Age band", "answer": "18-29",
         "value": None, "type": "single"},
        {"rater": "r1", "questionnaire": "pre", "question": "dev", "question_text": "Device", "answer": "headphones;laptop",
         "value": None, "type": "multiple"},
        {"rater": "r2", "questionnaire": "pre", "question": "dev", "question_text": "Device", "answer": "laptop",
         "value": None, "type": "multiple"},
        {"rater": "r1", "questionnaire": "post", "question": "fatigue", "question_text": "Tired?", "answer": "4",
         "value": 4, "type": "likert"},
        {"rater": "r2", "questionnaire": "post", "question": "fatigue", "question_text": "Tired?", "answer": "2",
         "value": 2, "type": "likert"},
        {"rater": "r3", "questionnaire": "post", "question": "fatigue", "question_text": "Tired?", "answer": "",
         "value": None, "type": "likert"},
    ])
    questions, answers = qn.summary(frame)
    counts = answers.set_index(["question", "answer"])["n"]
    assert counts[("age", "18-29")] == 2 and counts[("age", "30-39")] == 1
    assert counts[("dev", "laptop")] == 2 and counts[("dev", "headphones")] == 1  # multiple choices split on ';'
    fatigue = questions.set_index("question").loc["fatigue"]
    assert (fatigue["n_answered"], fatigue["mean"], fatigue["median"]) == (2, 3.0, 3.0)
    assert fatigue["sd"] == pytest.approx(np.sqrt(2))


def test_report_sections_follow_the_kinds(tmp_path):
    html = build_report(None, None, tmp_path, n_boot=50, mushra=mushra_frame(), cmos=cmos_frame(),
                        conditions=CONDITIONS + [{"name": "base"}, {"name": "new"}], design_hash="cd" * 32)
    text = html.read_text()
    results = json.loads((tmp_path / "results.json").read_text())
    assert 'id="section-mushra"' in text and 'id="section-cmos"' in text and 'id="section-ratings"' not in text
    assert "mushra_boxplots" in text and (tmp_path / "plots" / "mushra_boxplots.svg").exists()
    assert results["screening"]["excluded_raters"] == ["p2"] and "BS.1534 post-screening" in text
    assert [row["condition"] for row in results["screened"]["mushra"]["means"]] == [
        "hidden_ref", "anchor35", "sysA", "sysB"]
    assert "Hidden reference" in text and "CMOS new relative to base: +1.17" in text


def test_without_a_condition_list_mushra_roles_come_from_the_export():
    from evalsite.analysis.report import analyze

    results = analyze(mushra=mushra_frame(), n_boot=20)
    roles = {c["name"]: c["role"] for c in results["meta"]["conditions"]}
    assert roles == {"hidden_ref": "hidden_reference", "anchor35": "anchor", "sysA": "", "sysB": ""}
    assert results["screening"]["excluded_raters"] == ["p2"]


def test_the_standards_kinds_report_the_screened_raters_by_default():
    """BS.1534-3 (4.1.2) leaves the assessors post-screening rejects out of the results, P.808 the raters
    who fail its checks: MUSHRA, ACR and CMOS studies make the screened set primary unless told otherwise;
    the paper's kinds keep every rater."""
    from evalsite.analysis.report import analyze

    results = analyze(mushra=mushra_frame(), n_boot=20, conditions=CONDITIONS)
    assert results["meta"]["primary"] == "screened" and "BS.1534-3" in results["meta"]["primary_reason"]
    # p2 (hidden reference 85 on one page of four) is out of the primary means: p1, p3 and p4's 12 scores
    href = results["screened"]["mushra"]["means"].set_index("condition").loc["hidden_ref"]
    kept = [s[0] for rater, pages in SCORES.items() if rater != "p2" for s in pages]
    assert href["n"] == 12 and href["mean"] == pytest.approx(np.mean(kept), rel=1e-12)
    forced = analyze(mushra=mushra_frame(), n_boot=20, conditions=CONDITIONS, exclude_screened=False)
    assert forced["meta"]["primary"] == "all_raters"
    assert analyze(cmos=cmos_frame(), n_boot=20)["meta"]["primary"] == "screened"
    rng = np.random.default_rng(3)
    acr = pd.DataFrame([{"rater": r, "item": f"i{i}", "condition": c, "score": float(rng.integers(1, 6))}
                        for r in "abcd" for i in range(4) for c in ("x", "y")])
    assert analyze(ratings=acr, n_boot=20, kind="acr", score_range=(1, 5))["meta"]["primary"] == "screened"
    assert analyze(ratings=acr, n_boot=20, kind="rating", score_range=(1, 5))["meta"]["primary"] == "all_raters"


def test_mushra_means_per_item_with_t_intervals(tmp_path):
    """BS.1534-3 (9): the mean and its t interval per condition on each item too, in the report's tables."""
    build_report(None, None, tmp_path, n_boot=20, mushra=mushra_frame(), conditions=CONDITIONS)
    table = pd.read_csv(tmp_path / "tables" / "screened_mushra_item_means.csv")
    assert list(table["item"].unique()) == ["item0", "item1", "item2", "item3"] and len(table) == 16
    for page in range(4):
        for k, c in enumerate(CONDITIONS):
            scores = [SCORES[r][page][k] for r in ("p1", "p3", "p4")]   # p2 is screened out
            row = table[(table["item"] == f"item{page}") & (table["condition"] == c["name"])].iloc[0]
            low, high = stats.t.interval(0.95, 2, loc=np.mean(scores), scale=stats.sem(scores))
            assert row["n"] == 3 and row["mean"] == pytest.approx(np.mean(scores), rel=1e-12)
            assert (row["ci_low"], row["ci_high"]) == pytest.approx((low, high), rel=1e-9)
    everyone = pd.read_csv(tmp_path / "tables" / "all_raters_mushra_item_means.csv")
    assert set(everyone["n"]) == {4}
