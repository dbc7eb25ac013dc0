"""build_report writes a complete, self-contained, labelled and reproducible report."""
import json
import re

import pandas as pd
import pytest

from evalsite.analysis.ratings import bootstrap_means, matched
from evalsite.analysis.report import analyze, build_report
from evalsite.analysis.screening import data_rows
from evalsite.analysis.tables import clean_ratings

from .conftest import simulate


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    ratings, prefs = simulate(raters=6, speakers=2, sentences_per_speaker=2, seed=5)
    ratings.loc[ratings.rater == "r05", "score"] = 1.0  # a straight-liner the screening removes
    out = tmp_path_factory.mktemp("report")
    html = build_report(ratings, prefs, out, label="synthetic corpus demo-7", seed=9, n_boot=200,
                        exclude_screened=True)
    return out, html, ratings, prefs


def test_writes_every_output(built):
    out, html, _, _ = built
    assert html == out / "report.html"
    for name in ("report.pdf", "results.json", "tables.zip", "tables/screened_tukey.csv",
                 "tables/all_raters_preferences.csv", "tables/screening.csv"):
        assert (out / name).stat().st_size > 0, name
    for fig in ("fig8_naturalness", "fig9_preferences", "fig10_mismatch", "ratings_distribution"):
        assert (out / "plots" / f"{fig}.svg").exists() and (out / "plots" / f"{fig}.png").exists()
    pdf = (out / "report.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and len(re.findall(rb"/Type\s*/Page\b", pdf)) >= 6


def test_html_is_self_contained_and_labelled_synthetic(built):
    out, html, _, _ = built
    text = html.read_text()
    assert "SYNTHETIC DATA: not IEMOCAP results" in text and "synthetic corpus demo-7" in text
    assert text.count("<svg") >= 4
    assert not re.search(r"""(src|href)=["']?(https?:|//|/|[\w./-]+\.(png|svg|css|js))""", text)
    assert "F[7, " in text and "1 of 6 raters excluded (straight-lining: 1)" in text
    assert "57.6%, 95% CI [54.0%, 61.2%]" in text  # the paper's number, shown next to ours


def test_results_json_full_precision_and_consistent_with_tables(built):
    out, _, _, _ = built
    results = json.loads((out / "results.json").read_text())
    assert results["meta"]["seed"] == 9 and results["meta"]["synthetic"] is True
    assert results["meta"]["primary"] == "screened"
    assert results["screening"]["excluded_raters"] == ["r05"]
    screened, everyone = results["screened"]["ratings"], results["all_raters"]["ratings"]
    assert screened["anova"]["df2"] == 5 * 32 - 8 and everyone["anova"]["df2"] == 6 * 32 - 8
    tukey = pd.read_csv(out / "tables" / "screened_tukey.csv")
    assert tukey["p_adj"].tolist() == pytest.approx([row["p_adj"] for row in screened["tukey"]], rel=1e-12)
    # every table file says whether its numbers are synthetic, as the report does
    for table in (out / "tables").glob("*.csv"):
        assert set(pd.read_csv(table)["synthetic_data"]) <= {True}, table.name
    for key in ("pairwise_t", "bootstrap", "rm_anova", "friedman", "wilcoxon", "mixed_model", "agreement",
                "mismatch", "summary"):
        assert key in screened, key
    pairs = results["screened"]["preferences"]["pairs"]
    assert {p["pair"] for p in pairs} == {"separate-original", "jdbn3-original", "jdbn3-separate"}
    assert {"normal_99_9_low", "wilson_95_high", "clopper_pearson_99_9_low", "binom_p", "position_p"} <= set(pairs[0])


def test_seed_reaches_the_bootstrap(built):
    out, _, ratings, _ = built
    results = json.loads((out / "results.json").read_text())
    data = matched(data_rows(clean_ratings(ratings)))
    again = bootstrap_means(data, n_boot=200, seed=9)
    assert [row["ci_low"] for row in results["all_raters"]["ratings"]["bootstrap"]] == pytest.approx(
        list(again["ci_low"]), rel=1e-12)
    assert {row["seed"] for row in results["all_raters"]["ratings"]["bootstrap"]} == {9}


def test_not_synthetic_without_a_synthetic_label_and_either_table_optional(tmp_path):
    ratings, prefs = simulate(raters=3, speakers=1, sentences_per_speaker=1, seed=1)
    html = build_report(None, prefs, tmp_path / "p", label="IEMOCAP", n_boot=50)
    text = html.read_text()
    assert "SYNTHETIC DATA" not in text and "fig9_preferences" in text and "fig8_naturalness" not in text
    corpus = ratings.assign(corpus="synthetic corpus x")
    assert analyze(corpus, None, n_boot=50)["meta"]["synthetic"] is True
    with pytest.raises(ValueError):
        analyze(None, None)


def test_pdf_is_the_report_html_printed_with_title_block_and_page_numbers(built):
    import shutil
    import subprocess

    out, _, _, _ = built
    if not shutil.which("pdftotext"):
        pytest.skip("pdftotext (poppler-utils) is not installed")
    text = subprocess.run(["pdftotext", "-layout", str(out / "report.pdf"), "-"], capture_output=True, text=True,
                          check=True).stdout
    pages = text.split("\f")[:-1]
    assert len(pages) >= 3
    assert "Design hash" in pages[0] and "SYNTHETIC DATA: not IEMOCAP results" in pages[0]  # the title block
    for i, page in enumerate(pages, start=1):
        assert f"page {i} of {len(pages)}" in page  # the footer numbers every page
    # the sections' headings and figure captions, in the HTML's order (plots next to their sections)
    order = [text.index(s) for s in ("Ratings (screened)", "fig8_naturalness", "Preferences (screened)",
                                     "fig9_preferences", "Rater screening")]
    assert order == sorted(order)
    # typeset, not a monospace dump: no pandas-style '...' truncation and no '==' table banners
    assert "== " not in text and "..." not in text.replace("; ...", "")


def test_pdf_prints_while_another_playwright_session_runs_in_this_thread(tmp_path):
    """The browser tests hold a Playwright session for the whole test run; a report built meanwhile still prints."""
    from pathlib import Path

    from playwright.sync_api import sync_playwright

    from evalsite.analysis.pdf import CHROMIUM, html_to_pdf

    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} is not installed")
    with sync_playwright():
        html_to_pdf("<!DOCTYPE html><p>report</p>", tmp_path / "x.pdf", footer_title="t")
    assert (tmp_path / "x.pdf").read_bytes().startswith(b"%PDF")


def test_without_chromium_the_report_stands_and_says_the_pdf_is_missing(tmp_path, monkeypatch):
    from evalsite.analysis import pdf

    monkeypatch.setattr(pdf, "CHROMIUM", str(tmp_path / "no-chromium"))
    ratings, _ = simulate(raters=3, speakers=1, sentences_per_speaker=1, seed=1)
    html = build_report(ratings, None, tmp_path / "r", n_boot=20)
    results = json.loads((tmp_path / "r" / "results.json").read_text())
    assert html.exists() and not (tmp_path / "r" / "report.pdf").exists()
    assert "no Chromium at" in results["not_computed_outputs"]["report.pdf"]
