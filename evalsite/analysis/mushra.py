"""MUSHRA (ITU-R BS.1534-3) analyses: post-screening on the hidden reference and the mid-range anchor, means with CIs, Friedman and
Wilcoxon signed-rank with Holm over the rater x condition means.

Input: the mushra frame (one row per rater, page and condition: ``rater, trial_index, item, condition, role,
score`` 0..100, ``played``), cleaned by ``tables.clean_mushra``.
"""
from dataclasses import asdict, dataclass

import pandas as pd

from . import ratings as rt


@dataclass(frozen=True)
class MushraScreening:
    """BS.1534-3 post-screening (4.1.2): exclude an assessor who rates the hidden reference below
    ``reference_below``, or the mid-range anchor above ``mid_anchor_above``, on more than ``max_share`` of the
    items (the Recommendation's 90, 90 and 15%). All configurable."""
    reference_below: float = 90.0
    max_share: float = 0.15
    mid_anchor_above: float = 90.0

    def describe(self):
        return (f"BS.1534 post-screening: a rater is excluded who scored the hidden reference below "
                f"{self.reference_below:g}, or the mid-range anchor above {self.mid_anchor_above:g}, on more "
                f"than {100 * self.max_share:g}% of the items.")

    def as_dict(self):
        return asdict(self)


def _items_past(frame, names, role, past, largest):
    """Per rater: the items showing a condition of ``role`` (or named in ``names``) and how many of them
    scored past the threshold (``past(score)``), the page's lowest score of it (largest=False) or highest."""
    is_it = frame["condition"].isin(names)
    if "role" in frame:
        is_it |= frame["role"] == role
    rows = frame[is_it]
    raters = pd.Index(sorted(frame["rater"].unique()), name="rater")
    if not len(rows):
        return pd.DataFrame({"size": 0, "sum": 0}, index=raters)
    per_page = rows.groupby(["rater", "trial_index"])["score"]
    per_page = per_page.max() if largest else per_page.min()
    return past(per_page).groupby(level="rater").agg(["size", "sum"]).reindex(raters, fill_value=0)


def post_screening(frame, hidden_reference, rules=MushraScreening(), mid_anchor=()):
    """One row per rater: items with a hidden reference, how many scored below the threshold, the share; the
    same for the mid-range anchor scored above its threshold; and ``excluded``. ``hidden_reference`` and
    ``mid_anchor``: the condition names with those roles (or the frame's role column, hidden_reference and
    mid_anchor). Without a mid-range anchor only the hidden reference's rule applies."""
    ref = _items_past(frame, hidden_reference, "hidden_reference", lambda s: s < rules.reference_below, False)
    anchor = _items_past(frame, mid_anchor, "mid_anchor", lambda s: s > rules.mid_anchor_above, True)
    out = pd.DataFrame({"reference_items": ref["size"].astype(int), "reference_below": ref["sum"].astype(int),
                        "mid_anchor_items": anchor["size"].astype(int), "mid_anchor_above": anchor["sum"].astype(int)},
                       index=ref.index)
    out["share_below"] = out["reference_below"] / out["reference_items"].where(out["reference_items"] > 0)
    out["share_above"] = out["mid_anchor_above"] / out["mid_anchor_items"].where(out["mid_anchor_items"] > 0)
    out["excluded"] = (out["share_below"] > rules.max_share) | (out["share_above"] > rules.max_share)
    return out.reset_index()[["rater", "reference_items", "reference_below", "share_below", "mid_anchor_items",
                              "mid_anchor_above", "share_above", "excluded"]]


def means(frame, conditions=None, level=0.95):
    """Per condition: n, mean, SD and the t interval of the mean, mean +/- t(0.975, n-1) s / sqrt(n)
    (BS.1534-3, section 9.3: confidence intervals from Student's t)."""
    return rt.condition_summary(frame, level=level, conditions=conditions)


def item_means(frame, conditions=None, level=0.95):
    """Per test item and condition: n, mean, SD and the t interval, as ``means`` (BS.1534-3, section 9:
    the mean and its interval for each condition on each item as well as over all of them); items in
    first-appearance order."""
    parts = [means(rows, conditions=conditions, level=level).assign(item=item)
             for item, rows in frame.groupby("item", sort=False)]
    if not parts:
        return pd.DataFrame(columns=["item", "condition", "n", "mean", "sd", "sem", "ci_low", "ci_high"])
    table = pd.concat(parts, ignore_index=True)
    return table[["item"] + [c for c in table.columns if c != "item"]]


def within(frame, conditions=None):
    """Friedman over the rater x condition means, Wilcoxon signed-rank for each pair with Holm (ratings.py)."""
    return rt.friedman_wilcoxon(frame, conditions=conditions)
