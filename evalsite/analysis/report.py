"""Run every analysis on the tidy tables and write the report: HTML, PDF, results.json, tables/*.csv, plots.

``analyze`` returns nested dicts of numbers and DataFrames for two rater sets, ``all_raters`` and
``screened``; ``build_report`` writes them out. Key names in results.json are listed in docs/statistics.md.
Everything runs over the study's own conditions (``conditions.ConditionSet``); the paper's named comparisons
and the table next to the paper appear only for the paper preset. Sections follow the kinds present: ratings
(rating, acr), preferences, mushra, cmos, questionnaire.
"""
import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
from django.template import Context, Engine

from . import agreement, cmos as cm, mushra as ms, paper_preset, plots, preferences as prefs, questionnaire as qn
from . import pdf, ratings as rt, screening
from .conditions import ROLES, condition_set
from .formatting import format_chi2, format_ci, format_f, format_number, format_p, format_pct
from .tables import (NotComputed, clean_cmos, clean_mushra, clean_preferences, clean_questionnaire, clean_ratings)

SYNTHETIC_NOTE = "SYNTHETIC DATA: not IEMOCAP results"
RATER_SETS = ("all_raters", "screened")
RATING_STEPS = ("anova", "summary", "tukey", "pairwise_t", "bootstrap", "rm_anova", "friedman_wilcoxon",
                "mixed_model", "agreement")
# The kinds whose standard leaves the assessors its screening rejects out of the results: BS.1534-3's
# post-screening (4.1.2) for MUSHRA, P.808's data screening for ACR and CCR (CMOS). Other studies (the
# paper's rating and preference studies, which report every rater) keep all raters as the primary set.
SCREENED_BY_STANDARD = {"mushra": "ITU-R BS.1534-3", "acr": "ITU-T P.808", "cmos": "ITU-T P.808"}


def primary_set(exclude_screened: bool | None, kind: str, tables) -> tuple[str, str]:
    """(the primary rater set, why): ``exclude_screened`` when given (True: screened, False: all raters),
    else by the study's kind (SCREENED_BY_STANDARD) or, without one, by the tables analysed."""
    if exclude_screened is not None:
        return ("screened", "asked for (--exclude-screened)") if exclude_screened else \
            ("all_raters", "asked for (--all-raters)")
    kinds = {k for k in kind.split(",") if k} | {k for k in ("mushra", "cmos") if k in tables}
    standards = sorted({SCREENED_BY_STANDARD[k] for k in kinds if k in SCREENED_BY_STANDARD})
    if standards:
        return "screened", f"{' and '.join(standards)} leave the raters screening excludes out of the results"
    return "all_raters", "every rater, as the paper reports; the screened set is the sensitivity check"


def _run(steps, out, n_rows):
    """Run each analysis; one the data cannot support goes under ``not_computed`` with its reason and rows."""
    for key, step in steps.items():
        try:
            value = step()
        except NotComputed as exc:
            out.setdefault("not_computed", {})[key] = {"reason": exc.reason, "n_rows": exc.n_rows}
            continue
        except (ValueError, ZeroDivisionError, np.linalg.LinAlgError) as exc:
            # Degenerate data (one value everywhere, a singular design) make single analyses undefined.
            out.setdefault("not_computed", {})[key] = {"reason": f"{type(exc).__name__}: {exc}", "n_rows": n_rows}
            continue
        if key == "friedman_wilcoxon":
            out["friedman"], out["wilcoxon"] = value["friedman"], value["wilcoxon"]
        else:
            out[key] = value


def analyze_ratings(ratings, conditions=None, seed=0, n_boot=2000):
    """Every ratings analysis on one rater set (data rows only), over ``conditions`` (a ConditionSet)."""
    conditions = conditions or condition_set(labels=ratings["condition"])
    names = conditions.names
    data = rt.matched(ratings)
    out = {"n_ratings": len(data), "n_raters": int(data["rater"].nunique()), "n_items": int(data["item"].nunique())}
    mismatched = ratings["mismatched"].astype(bool)
    with_mismatch = conditions.paper or bool(mismatched.any())
    if data["condition"].nunique() < 2 or out["n_raters"] < 2:
        reason = (f"{data['condition'].nunique()} condition(s) and {out['n_raters']} rater(s); every analysis "
                  "needs at least two of each")
        out["not_computed"] = {key: {"reason": reason, "n_rows": len(data)} for key in RATING_STEPS}
        if with_mismatch:
            out["not_computed"]["mismatch"] = {"reason": reason, "n_rows": int(mismatched.sum())}
        return out
    steps = {
        "anova": lambda: rt.one_way_anova(data, conditions=names),
        "summary": lambda: rt.condition_summary(data, conditions=names),
        "tukey": lambda: rt.tukey_hsd(data, conditions=names),
        "pairwise_t": lambda: rt.pairwise_ttests(data, conditions=names),
        "bootstrap": lambda: rt.bootstrap_means(data, n_boot=n_boot, seed=seed, conditions=names),
        "rm_anova": lambda: rt.rm_anova(data, conditions=names),
        "friedman_wilcoxon": lambda: rt.friedman_wilcoxon(data, conditions=names),
        "mixed_model": lambda: rt.mixed_model(data, conditions=names),
        "agreement": lambda: agreement.agreement(data),
    }
    if with_mismatch:
        # The paper's Fig. 10 condition; in another study the condition that has mismatched versions.
        target = paper_preset.MISMATCH_CONDITION if conditions.paper else \
            conditions.levels(ratings.loc[mismatched, "condition"])[0]
        steps["mismatch"] = lambda: rt.matched_vs_mismatched(ratings, condition=target)
    _run(steps, out, len(data))
    absent = [c for c in names if c not in set(data["condition"])]
    if absent:
        # A condition of the study with no rating would otherwise just be missing from every table.
        out.setdefault("not_computed", {})["conditions_without_ratings"] = {
            "reason": f"no ratings of {', '.join(absent)}: left out of every analysis above", "n_rows": 0}
    return out


def analyze_preferences(preferences, tie_rule="exclude", conditions=None):
    return {"n_trials": len(preferences), "n_raters": int(preferences["rater"].nunique()),
            "pairs": prefs.preference_table(preferences, tie_rule=tie_rule, conditions=conditions),
            "position_bias": prefs.position_bias(preferences)}


def analyze_mushra(frame, conditions):
    """MUSHRA: means with t intervals (over all items and per item), Friedman and Wilcoxon (Holm) over the
    rater x condition means."""
    names = conditions.names
    out = {"n_scores": len(frame), "n_raters": int(frame["rater"].nunique()), "n_items": int(frame["item"].nunique())}
    _run({"means": lambda: ms.means(frame, conditions=names),
          "item_means": lambda: ms.item_means(frame, conditions=names),
          "friedman_wilcoxon": lambda: ms.within(frame, conditions=names)}, out, len(frame))
    return out


def _cmos_pairs(frame, conditions):
    if conditions.pairs:
        return conditions.pairs
    rank = conditions.rank()
    return conditions.pair_order({tuple(sorted((a, b), key=lambda c: rank.get(c, 0)))
                                  for a, b in zip(frame["left"], frame["right"])})


def analyze_cmos(frame, conditions):
    table = cm.cmos_table(frame, pairs=_cmos_pairs(frame, conditions))
    return {"n_trials": len(frame), "n_raters": int(frame["rater"].nunique()), "pairs": table}


def _labels(frames):
    """Condition labels in first-appearance order over every frame (what a derived condition list uses)."""
    out = []
    for key, frame in frames.items():
        if frame is None:
            continue
        columns = ("condition",) if key in ("ratings", "mushra") else ("left", "right")
        for column in columns:
            if column in frame:
                out += list(frame[column].astype(str))
    return out


def analyze(ratings=None, preferences=None, seed=0, n_boot=2000, tie_rule="exclude",
            rules=screening.ScreeningRules(), exclude_screened=None, label="", synthetic=None,
            drop_duplicates=False, *, mushra=None, cmos=None, questionnaire=None, conditions=None, pairs=None,
            kind="", design_hash="", preset="", score_range=None, mushra_rules=ms.MushraScreening()):
    """All analyses, with and without the screened-out raters. Frames are validated first (tables.clean_*).

    ``conditions``: the study's condition list (``{name, display, order, role}``), derived from the data when
    None; ``pairs``: the study's preference/CMOS pairs; ``kind``: the study kind; ``design_hash``: the study
    design's hash (carried into results.json and the report); ``score_range``: the rating scale.
    ``exclude_screened``: which rater set is primary (figures, tables, headline); None: by the kind's
    standard (primary_set).
    """
    raw = {"ratings": ratings, "preferences": preferences, "mushra": mushra, "cmos": cmos}
    if all(f is None for f in raw.values()):
        raise ValueError("nothing to analyse: give ratings, preferences, mushra or cmos frames")
    cset = condition_set(conditions, _labels(raw), pairs, preset)
    if not conditions and mushra is not None and "role" in mushra:
        # A derived list takes each condition's role from the MUSHRA export (hidden_reference, anchor, ...).
        roles = {str(c).strip(): str(r).strip() for c, r in zip(mushra["condition"], mushra["role"].fillna(""))
                 if str(r).strip() in ROLES and str(r).strip()}
        spec = [{**c, "role": roles.get(c["name"], c["role"])} for c in cset.as_list()]
        cset = condition_set(spec, pairs=pairs, preset=preset)
    clean = {}
    if ratings is not None:
        clean["ratings"] = clean_ratings(ratings, drop_duplicates=drop_duplicates, conditions=cset,
                                         score_range=score_range)
    if preferences is not None:
        clean["preferences"] = clean_preferences(preferences, drop_duplicates=drop_duplicates, conditions=cset)
    if mushra is not None:
        clean["mushra"] = clean_mushra(mushra, drop_duplicates=drop_duplicates, conditions=cset)
    if cmos is not None:
        clean["cmos"] = clean_cmos(cmos, drop_duplicates=drop_duplicates, conditions=cset)
    ratings, preferences = clean.get("ratings"), clean.get("preferences")
    questionnaire = None if questionnaire is None else clean_questionnaire(questionnaire)
    dropped = {name: f.attrs["duplicates_dropped"] for name, f in clean.items() if f.attrs["duplicates_dropped"]["count"]}
    # Screening sees every trial table: MUSHRA scores count as ratings, CMOS trials as preferences.
    rated = pd.concat([f for f in (ratings, clean.get("mushra")) if f is not None], ignore_index=True) \
        if ratings is not None or "mushra" in clean else None
    compared = pd.concat([f for f in (preferences, clean.get("cmos")) if f is not None], ignore_index=True) \
        if preferences is not None or "cmos" in clean else None
    screened = screening.screen_raters(rated, compared, rules)
    screen_summary = screening.summary(screened, rules, rated, compared)
    if "mushra" in clean:
        post = ms.post_screening(screening.data_rows(clean["mushra"]), cset.with_role("hidden_reference"), mushra_rules,
                                 mid_anchor=cset.with_role("mid_anchor"))
        screened = screened.merge(post.rename(columns={"excluded": "bs1534_excluded"}), on="rater", how="left")
        hit = screened["bs1534_excluded"].fillna(False).astype(bool)
        screened.loc[hit, "reasons"] = screened.loc[hit, "reasons"].map(
            lambda r: ", ".join(filter(None, [r, "BS.1534 post-screening"])))
        screened["excluded"] = screened["excluded"] | hit
        screen_summary = screening.summary(screened, rules, rated, compared)
        screen_summary["rule"] += " " + mushra_rules.describe()
        screen_summary["mushra_rules"] = mushra_rules.as_dict()
        screen_summary["checks_available"]["BS.1534 post-screening"] = bool(cset.with_role("hidden_reference")) or \
            bool((clean["mushra"]["role"] == "hidden_reference").any())
        screen_summary["checks_available"]["BS.1534 mid-range anchor"] = bool(cset.with_role("mid_anchor")) or \
            bool((clean["mushra"]["role"] == "mid_anchor").any())
    excluded = set(screened.loc[screened["excluded"], "rater"])
    corpus_labels = sorted({str(v) for f in clean.values() if "corpus" in f for v in f["corpus"].unique() if str(v)})
    if synthetic is None:
        synthetic = "synthetic" in label.lower() or any("synthetic" in c.lower() for c in corpus_labels)
    kinds = [k for k in ("ratings", "preferences", "mushra", "cmos") if k in clean]
    primary, primary_reason = primary_set(exclude_screened, kind, clean)
    results = {
        "meta": {"label": label or ", ".join(corpus_labels), "synthetic": bool(synthetic), "seed": seed,
                 "n_boot": n_boot, "tie_rule": tie_rule, "tie_rule_text": prefs.TIE_RULE_TEXT[tie_rule],
                 "primary": primary, "primary_reason": primary_reason, "duplicates_dropped": dropped,
                 "kind": kind or ",".join(kinds), "tables": kinds + (["questionnaire"] if questionnaire is not None else []),
                 "design_hash": design_hash or "", "preset": "paper" if cset.paper else "",
                 "conditions": cset.as_list(), "pairs": [list(p) for p in cset.pairs],
                 "score_range": list(score_range) if score_range else None},
        "screening": screen_summary,
        "screening_table": screened,
        "frames": {**clean, "questionnaire": questionnaire},
    }
    if questionnaire is not None:
        questions, counts = qn.summary(questionnaire)
        results["questionnaire"] = {"questions": questions, "answers": counts,
                                    "n_raters": int(questionnaire["rater"].nunique())}
    for name in RATER_SETS:
        if name == "screened" and not excluded:
            results[name] = results["all_raters"]  # nobody excluded: the same analyses, not recomputed
            continue
        keep = (lambda f: f[~f["rater"].isin(excluded)]) if name == "screened" else (lambda f: f)
        block = {}
        if ratings is not None:
            block["ratings"] = analyze_ratings(keep(screening.data_rows(ratings)), cset, seed=seed, n_boot=n_boot)
        if preferences is not None:
            block["preferences"] = analyze_preferences(keep(screening.data_rows(preferences)), tie_rule, cset)
        if "mushra" in clean:
            block["mushra"] = analyze_mushra(keep(screening.data_rows(clean["mushra"])), cset)
        if "cmos" in clean:
            block["cmos"] = analyze_cmos(keep(screening.data_rows(clean["cmos"])), cset)
        results[name] = block
    return results


def not_computed(results, rater_set=None):
    """(table, analysis, reason, rows) for every analysis not computed in a rater set (the primary one)."""
    block = results[rater_set or results["meta"]["primary"]]
    return [(table, key, v["reason"], v["n_rows"]) for table, r in block.items()
            for key, v in r.get("not_computed", {}).items()]


def computed(results, rater_set=None):
    block = results[rater_set or results["meta"]["primary"]]
    return [(table, key) for table, r in block.items() for key in r
            if key not in ("not_computed",) and not key.startswith("n_")]


# ---------------------------------------------------------------- statements


def _cset(results):
    meta = results["meta"]
    return condition_set(meta["conditions"], pairs=meta["pairs"], preset=meta["preset"])


def rating_statements(r, cset, kind=""):
    """Headline sentences for the ratings of one rater set."""
    d = cset.display
    out = []
    if "anova" in r:
        a = r["anova"]
        out.append(f"One-way ANOVA of score by condition: {format_f(a['f'], a['df1'], a['df2'], a['p'])}, "
                   f"\u03b7\u00b2 = {a['eta2']:.3f}.")
    if "summary" in r and kind == "acr":
        mos = "; ".join(f"{d(row.condition)} {row.mean:.2f} {format_ci(row.ci_low, row.ci_high)}"
                        for row in r["summary"].itertuples())
        out.append(f"MOS per condition with 95% CI (t interval, mean \u00b1 t(0.975, n\u22121) s/\u221an): {mos}.")
    if "tukey" in r:
        if cset.paper:
            out += paper_preset.tukey_statements(r["tukey"], rt.TUKEY_P_FLOOR)
        else:
            t = r["tukey"]
            sig = t[t["p_adj"] < 0.05]
            out.append(f"Tukey HSD: {len(sig)} of {len(t)} condition pairs differ at 0.05 (adjusted)"
                       + (": " + "; ".join(f"{d(row.b)} \u2212 {d(row.a)} {row.diff:+.3f}, "
                                           f"{format_p(row.p_adj, floor=rt.TUKEY_P_FLOOR)}"
                                           for row in sig.head(10).itertuples()) if len(sig) else "")
                       + ("; ..." if len(sig) > 10 else "") + ".")
    if "rm_anova" in r:
        m = r["rm_anova"]
        out.append(f"Repeated-measures ANOVA on rater means: {format_f(m['f'], m['df1'], m['df2'], m['p'])}, "
                   f"partial \u03b7\u00b2 = {m['partial_eta2']:.3f} (Greenhouse-Geisser \u03b5 = "
                   f"{m['gg_epsilon']:.3f}, {format_p(m['p_gg'])}).")
    if "mixed_model" in r:
        mm = r["mixed_model"]
        caveat = "" if mm["converged"] and not mm["warnings"] else \
            f" (fit warnings: {'; '.join(mm['warnings']) or 'did not converge'})"
        out.append(f"Mixed model (rater and item random intercepts), Wald test of condition: "
                   f"{format_chi2(mm['wald_chi2'], mm['wald_df'], mm['wald_p'])}; variances rater "
                   f"{mm['var_rater']:.3f}, item {mm['var_item']:.3f}, residual {mm['var_residual']:.3f}"
                   f"{caveat}.")
    if "friedman" in r:
        f = r["friedman"]
        out.append(f"Friedman test on rater means: {format_chi2(f['chi2'], f['df'], f['p'])}.")
    if "icc2_1" in r.get("agreement", {}):
        ag = r["agreement"]
        out.append(f"Inter-rater agreement: ICC(2,1) = {ag['icc2_1']:.3f}, ICC(2,k) = {ag['icc2_k']:.3f} "
                   f"(k = {ag['k_judges']} raters x {ag['n_targets_complete']} stimuli, the complete block; "
                   f"{ag['raters_dropped']} rater(s) and {ag['targets_dropped']} stimuli left out); "
                   f"Krippendorff's \u03b1 (interval, all stimuli) = {ag['alpha_interval']:.3f}.")
    if "mismatch" in r:
        mm = r["mismatch"]
        out.append(f"{d(mm['condition'])} matched vs mismatched: "
                   f"{format_f(mm['f'], mm['df1'], mm['df2'], mm['p'])}.")
    return out


def preference_statements(p, cset):
    d = cset.display
    out = []
    for row in p.get("pairs", pd.DataFrame()).itertuples():
        out.append(f"{d(row.first)} chosen over {d(row.second)} "
                   f"{format_pct(row.prop_first)} of {row.n:g} trials; 95% CI "
                   f"{format_ci(row.normal_95_low, row.normal_95_high, percent=True)} (normal; Wilson with "
                   f"continuity correction {format_ci(row.wilson_cc_95_low, row.wilson_cc_95_high, percent=True)}), "
                   f"99.9% CI {format_ci(row.normal_99_9_low, row.normal_99_9_high, percent=True)}; exact binomial "
                   f"{format_p(row.binom_p)}; {row.n_none} no-preference.")
    if "position_bias" in p:
        pb = p["position_bias"]
        out.append(f"Position bias: left chosen {format_pct(pb['prop_left'])} of decisive trials "
                   f"({pb['n_left']}/{pb['n_left'] + pb['n_right']}), exact binomial {format_p(pb['position_p'])}.")
    return out


def mushra_statements(m, cset):
    d = cset.display
    out = []
    if "means" in m:
        out.append("MUSHRA mean per condition with 95% CI (t interval, BS.1534-3): " + "; ".join(
            f"{d(row.condition)} {row.mean:.1f} {format_ci(row.ci_low, row.ci_high, digits=1)}"
            for row in m["means"].itertuples()) + ".")
    if "friedman" in m:
        f = m["friedman"]
        w = m["wilcoxon"]
        out.append(f"Friedman test on rater means: {format_chi2(f['chi2'], f['df'], f['p'])}; Wilcoxon signed-rank "
                   f"(Holm): {int((w['p_holm'] < 0.05).sum())} of {len(w)} pairs differ at 0.05.")
    return out


def cmos_statements(c, cset):
    d = cset.display
    return [f"CMOS {d(row.b)} relative to {d(row.a)}: {row.cmos:+.2f}, 95% CI {format_ci(row.ci_low, row.ci_high)} "
            f"(n = {row.n}); sign test {row.n_b_better} better / {row.n_a_better} worse / {row.n_equal} equal, "
            f"{format_p(row.sign_p)}." for row in c.get("pairs", pd.DataFrame()).itertuples()]


def statements(block, meta=None, cset=None):
    """Headline sentences for one rater set, section by section, then what was not computed and why."""
    meta = meta or {}
    cset = cset or condition_set(meta.get("conditions"), pairs=meta.get("pairs"), preset=meta.get("preset", ""))
    out = []
    for table, info in meta.get("duplicates_dropped", {}).items():
        out.append(f"{info['count']} exact duplicate {table} row(s) dropped (first at {info['line_kind']}(s) "
                   f"{', '.join(map(str, info['first_lines']))}).")
    out += rating_statements(block.get("ratings", {}), cset, meta.get("kind", ""))
    out += preference_statements(block.get("preferences", {}), cset)
    out += mushra_statements(block.get("mushra", {}), cset)
    out += cmos_statements(block.get("cmos", {}), cset)
    for table, r in block.items():
        for key, why in r.get("not_computed", {}).items():
            out.append(f"Not computed: {table} {key} ({why['reason']}; {why['n_rows']} rows).")
    return out


def paper_comparison(block):
    """(quantity, the paper's value, this study's value); for the paper preset only (see report_context)."""
    return paper_preset.comparison(block, rt.TUKEY_P_FLOOR)


# ---------------------------------------------------------------- tables and JSON


def _scalars(d):
    return pd.DataFrame([{k: v for k, v in d.items() if np.isscalar(v)}])


def section_tables(results, name):
    """{section: {table name: DataFrame}} for one rater set."""
    out = {}
    block = results[name]
    r = block.get("ratings", {})
    t = {}
    for key in ("summary", "tukey", "pairwise_t", "bootstrap", "wilcoxon"):
        if key in r:
            t[key] = r[key]
    for key in ("anova", "rm_anova", "friedman", "agreement"):
        if key in r:
            t[key] = _scalars(r[key])
    if "mixed_model" in r:
        mm = r["mixed_model"]
        t["mixed_fixed"], t["mixed_pairs"], t["mixed_model"] = mm["fixed"], mm["pairs"], _scalars(mm)
    if "mismatch" in r:
        mm = r["mismatch"]
        t["mismatch_anova"], t["mismatch_summary"] = _scalars(mm), mm["summary"]
        if "per_speaker" in mm:
            t["mismatch_per_speaker"] = mm["per_speaker"]
    if t:
        out["ratings"] = t
    p = block.get("preferences", {})
    if "pairs" in p:
        out["preferences"] = {"preferences": p["pairs"], "position_bias": pd.DataFrame([p["position_bias"]])}
    m = block.get("mushra", {})
    t = {}
    if "means" in m:
        t["mushra_means"] = m["means"]
    if "item_means" in m:
        t["mushra_item_means"] = m["item_means"]
    if "friedman" in m:
        t["mushra_friedman"], t["mushra_wilcoxon"] = _scalars(m["friedman"]), m["wilcoxon"]
    if t:
        out["mushra"] = t
    c = block.get("cmos", {})
    if "pairs" in c:
        out["cmos"] = {"cmos": c["pairs"]}
    return out


def tables(results):
    """Every table as a DataFrame, named ``<rater set>_<table>`` (screening: ``screening``)."""
    out = {"screening": results["screening_table"]}
    if "questionnaire" in results:
        out["questionnaire_questions"] = results["questionnaire"]["questions"]
        out["questionnaire_answers"] = results["questionnaire"]["answers"]
    for name in RATER_SETS:
        for section in section_tables(results, name).values():
            for key, df in section.items():
                out[f"{name}_{key}"] = df
    return out


def jsonable(obj):
    """Plain JSON types at full precision; DataFrames become lists of records; NaN and inf become null."""
    if isinstance(obj, pd.DataFrame):
        return [jsonable(r) for r in obj.to_dict(orient="records")]
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


# ---------------------------------------------------------------- writing


def _primary_rows(results, frame_name):
    rows = results["frames"].get(frame_name)
    if rows is None:
        return None
    rows = screening.data_rows(rows)
    if results["meta"]["primary"] == "screened":
        rows = rows[~rows["rater"].isin(results["screening"]["excluded_raters"])]
    return rows


def _figures(results, note):
    """{section: [(name, figure)]} for the primary rater set's plots."""
    cset = _cset(results)
    block = results[results["meta"]["primary"]]
    r, p, m = block.get("ratings", {}), block.get("preferences", {}), block.get("mushra", {})
    scale = tuple(results["meta"]["score_range"] or (0, 5) if cset.paper else results["meta"]["score_range"] or ())
    figs = {}
    if "bootstrap" in r:
        rows = rt.matched(_primary_rows(results, "ratings"))
        scale = scale or (min(0.0, float(rows["score"].min())), max(1.0, float(rows["score"].max())))
        figs.setdefault("ratings", []).append(("fig8_naturalness" if cset.paper else "means", plots.naturalness(
            r["bootstrap"], note, display=cset.display, score_range=scale,
            ylabel="naturalness" if cset.paper else "score",
            title="Mean " + ("naturalness" if cset.paper else "score") + " per condition (95% CI, bootstrap over raters)")))
        figs["ratings"].append(("ratings_distribution", plots.distribution(
            rows, cset.levels(rows["condition"]), note, display=cset.display, score_range=scale)))
    if "per_speaker" in r.get("mismatch", {}):
        figs.setdefault("ratings", []).append(("fig10_mismatch", plots.mismatch(
            r["mismatch"]["per_speaker"], note,
            title=f"{cset.display(r['mismatch']['condition'])}, matched vs mismatched training speaker")))
    if "pairs" in p and len(p["pairs"]):
        figs["preferences"] = [("fig9_preferences" if cset.paper else "preferences",
                                plots.preferences(p["pairs"], note=note, display=cset.display))]
    if "means" in m:
        rows = _primary_rows(results, "mushra")
        figs["mushra"] = [
            ("mushra_boxplots", plots.boxplots(rows, cset.levels(rows["condition"]), note, display=cset.display)),
            ("mushra_means", plots.naturalness(m["means"], note, display=cset.display, score_range=(0, 100),
                                               ylabel="MUSHRA score",
                                               title="MUSHRA mean per condition (95% t interval)"))]
    return figs


_CONDITION_COLUMNS = ("a", "b", "condition", "first", "second")


def _display_table(df, max_rows=60, p_floor=0.0, display=str):
    """Headers and rows of strings; p-value columns through format_p, other floats to 3-4 decimals."""
    headers = list(df.columns)
    rows = []
    for record in df.head(max_rows).itertuples(index=False):
        cells = []
        for column, value in zip(headers, record):
            if column in _CONDITION_COLUMNS and isinstance(value, str):
                cells.append(display(value))
            elif isinstance(value, (float, np.floating)) and (column == "p" or column.startswith("p_") or
                                                                column.endswith("_p")):
                cells.append(format_p(float(value), bare=True, floor=p_floor))
            elif isinstance(value, (float, np.floating)):
                cells.append(format_number(float(value), 4 if abs(value) < 1 else 3 if abs(value) < 1000 else 0))
            elif isinstance(value, (bool, np.bool_)):
                cells.append("yes" if value else "")
            else:
                cells.append(str(value))
        rows.append(cells)
    if len(headers) > 12 and len(rows) <= 8:
        # A wide table of few rows (one per preference pair, one scalar result) reads, and prints, transposed.
        return {"headers": ["", *[r[0] for r in rows]] if headers[0] in ("pair", "a", "condition", "rater") else
                ["", *[str(i + 1) for i in range(len(rows))]],
                "rows": [[h, *[r[i] for r in rows]] for i, h in enumerate(headers)], "truncated": False,
                "wide": False, "transposed": True}
    return {"headers": headers, "rows": rows, "truncated": len(df) > max_rows, "wide": len(headers) > 10}


def _inline_svg(path):
    text = Path(path).read_text()
    return text[text.index("<svg"):]


def _engine():
    """A template engine of its own, so build_report also works where no Django project is configured."""
    return Engine(dirs=[str(Path(__file__).parent / "templates")], autoescape=True)


SECTION_TITLES = {"ratings": "Ratings", "preferences": "Preferences", "mushra": "MUSHRA (multi-stimulus)",
                  "cmos": "Comparison scale (CMOS)"}


def report_context(results, figures_svg=None, downloads=None):
    """What the templates show: title block, sections (statements, figures, tables), screening, all strings.

    ``figures_svg``: {section: [{name, svg}]} (a flat list is taken as the ratings section's)."""
    meta = results["meta"]
    primary = meta["primary"]
    other = "all_raters" if primary == "screened" else "screened"
    cset = _cset(results)
    if isinstance(figures_svg, list):
        figures_svg = {"ratings": figures_svg}
    figures_svg = figures_svg or {}
    block = results[primary]
    section_statements = {
        "ratings": rating_statements(block.get("ratings", {}), cset, meta.get("kind", "")),
        "preferences": preference_statements(block.get("preferences", {}), cset),
        "mushra": mushra_statements(block.get("mushra", {}), cset),
        "cmos": cmos_statements(block.get("cmos", {}), cset),
    }
    sections = []
    for key, named in section_tables(results, primary).items():
        shown = [(name, _display_table(df, p_floor=rt.TUKEY_P_FLOOR if name.endswith("tukey") else 0,
                                       display=cset.display)) for name, df in named.items()]
        sections.append({"key": key, "title": SECTION_TITLES[key], "statements": section_statements[key],
                         "figures": figures_svg.get(key, []), "tables": shown})
    questionnaire = None
    if "questionnaire" in results:
        q = results["questionnaire"]
        questionnaire = {"n_raters": q["n_raters"], "questions": _display_table(q["questions"], max_rows=200),
                         "answers": _display_table(q["answers"], max_rows=500)}
    return _as_text({
        "meta": meta, "synthetic_note": SYNTHETIC_NOTE, "screening": results["screening"],
        "skipped_checks": [k for k, ok in results["screening"]["checks_available"].items() if not ok] or ["none"],
        "primary_title": primary.replace("_", " "), "other_title": other.replace("_", " "),
        "statements": statements(block, meta, cset), "other_statements": statements(results[other], meta, cset),
        "data_notes": [f"{info['count']} exact duplicate {t} row(s) dropped (first at {info['line_kind']}(s) "
                       f"{', '.join(map(str, info['first_lines']))})." for t, info in meta["duplicates_dropped"].items()],
        "paper": paper_comparison(block) if cset.paper else [],
        "conditions": [{"name": c.name, "display": c.display, "role": c.role} for c in cset.conditions],
        "not_computed": [{"table": t, "analysis": k, "reason": why, "n_rows": n} for t, k, why, n in
                         not_computed(results)],
        "screening_table": _display_table(results["screening_table"], max_rows=500),
        "sections": sections, "questionnaire": questionnaire, "downloads": downloads or [],
        "figures": [f for figs in figures_svg.values() for f in figs],
    })


def _as_text(obj):
    """Numbers as strings, so templates never reach Django's localisation (and its settings)."""
    if isinstance(obj, dict):
        return {k: _as_text(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_as_text(v) for v in obj]
    if isinstance(obj, (bool, np.bool_, str)) or obj is None:
        return obj
    return str(obj)


def build_report(ratings_df=None, preferences_df=None, out_dir="report", label="", seed=0, synthetic=None,
                 exclude_screened=None, tie_rule="exclude", rules=screening.ScreeningRules(), n_boot=2000,
                 drop_duplicates=False, progress=None, **frames_and_design):
    """Analyse and write everything under out_dir; return the path of report.html.

    ``progress(fraction, step)``, when given, is told before each stage (the background report worker).

    ``frames_and_design``: ``mushra``, ``cmos``, ``questionnaire`` frames and the study's ``conditions``,
    ``pairs``, ``kind``, ``design_hash``, ``preset``, ``score_range`` (see ``analyze``).
    Writes report.html (self-contained: inline SVG), report.pdf (that HTML printed by headless Chromium),
    results.json, tables/*.csv, tables.zip and plots/*.svg|png (for the primary rater set).
    """
    progress = progress or (lambda fraction, step: None)
    out = Path(out_dir)
    (out / "tables").mkdir(parents=True, exist_ok=True)
    progress(0.0, "statistics")
    results = analyze(ratings_df, preferences_df, seed=seed, n_boot=n_boot, tie_rule=tie_rule, rules=rules,
                      exclude_screened=exclude_screened, label=label, synthetic=synthetic,
                      drop_duplicates=drop_duplicates, **frames_and_design)
    note = SYNTHETIC_NOTE if results["meta"]["synthetic"] else ""
    progress(0.6, "plots")
    figures = _figures(results, note)
    svgs = {}
    for section, figs in figures.items():
        for name, fig in figs:
            svg_path, _ = plots.save(fig, out / "plots", name)
            svgs.setdefault(section, []).append({"name": name, "svg": _inline_svg(svg_path)})
            plots.close(fig)
    progress(0.75, "tables")
    named = tables(results)
    with zipfile.ZipFile(out / "tables.zip", "w", zipfile.ZIP_DEFLATED) as archive:
        for name, df in named.items():
            # a table leaves the report on its own: each says whether its numbers are synthetic
            df.assign(synthetic_data=bool(results["meta"]["synthetic"])).to_csv(out / "tables" / f"{name}.csv",
                                                                                index=False)
            archive.write(out / "tables" / f"{name}.csv", f"tables/{name}.csv")
    context = report_context(results, svgs)
    progress(0.8, "HTML and PDF")
    html = out / "report.html"
    html.write_text(_engine().get_template("analysis/report_file.html").render(Context(context)))
    try:
        pdf.html_to_pdf(html.read_text(), out / "report.pdf", footer_title=_footer(results))
    except pdf.PdfError as exc:
        results["not_computed_outputs"] = {"report.pdf": str(exc)}
    (out / "results.json").write_text(json.dumps(jsonable({k: v for k, v in results.items() if k != "frames"}),
                                                 indent=1, allow_nan=False))
    # The site's report page renders from this (all strings), without recomputing anything.
    (out / "report_context.json").write_text(json.dumps(context))
    return html


def _footer(results):
    meta = results["meta"]
    parts = ["Visual Prosody Lab report"]
    if meta["synthetic"]:
        parts.append("SYNTHETIC DATA")
    if meta["design_hash"]:
        parts.append(f"design {meta['design_hash'][:12]}")
    return " \u00b7 ".join(parts)
