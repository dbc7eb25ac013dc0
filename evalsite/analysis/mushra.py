"""MUSHRA (ITU-R BS.1534-3) analyses: post-screening on the hidden reference, means with CIs, Friedman and
Wilcoxon signed-rank with Holm over the rater x condition means.

Input: the mushra frame (one row per rater, page and condition: ``rater, trial_index, item, condition, role,
score`` 0..100, ``played``), cleaned by ``tables.clean_mushra``.
"""
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from . import ratings as rt


@dataclass(frozen=True)
class MushraScreening:
    """BS.1534-3 post-screening: exclude an assessor who rates the hidden reference below ``reference_below`` on
    more than ``max_share`` of the items (the Recommendation's 90 and 15%). Both configurable."""
    reference_below: float = 90.0
    max_share: float = 0.15

    def describe(self):
        return (f"BS.1534 post-screening: a rater is excluded who scored the hidden reference below "
                f"{self.reference_below:g} on more than {100 * self.max_share:g}% of the items.")

    def as_dict(self):
        return asdict(self)


def post_screening(frame, hidden_reference, rules=MushraScreening()):
    """One row per rater: items with a hidden reference, how many scored below the threshold, the share, and
    ``excluded``. ``hidden_reference``: the condition names with role hidden_reference (or the frame's role)."""
    is_ref = frame["condition"].isin(hidden_reference)
    if "role" in frame:
        is_ref |= frame["role"] == "hidden_reference"
    ref = frame[is_ref]
    raters = pd.Index(sorted(frame["rater"].unique()), name="rater")
    if not len(ref):
        out = pd.DataFrame(index=raters, data={"reference_items": 0, "reference_below": 0, "share_below": np.nan,
                                               "excluded": False})
        return out.reset_index()
    per_page = ref.groupby(["rater", "trial_index"])["score"].min()  # one hidden reference per page
    below = (per_page < rules.reference_below).groupby(level="rater").agg(["size", "sum"])
    below = below.reindex(raters, fill_value=0)
    out = pd.DataFrame({"reference_items": below["size"].astype(int), "reference_below": below["sum"].astype(int)},
                       index=raters)
    out["share_below"] = out["reference_below"] / out["reference_items"].where(out["reference_items"] > 0)
    out["excluded"] = out["share_below"] > rules.max_share
    return out.reset_index()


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
