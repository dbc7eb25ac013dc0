"""ICC and Krippendorff's alpha against published worked examples."""
import numpy as np
import krippendorff
import pytest

from evalsite.analysis.agreement import agreement, icc_two_way, krippendorff_alpha_interval
from evalsite.analysis.ratings import matched
from evalsite.analysis.tables import clean_ratings

# Shrout & Fleiss (1979), Table 2: 6 targets x 4 judges.
SHROUT_FLEISS = [[9, 2, 5, 8], [6, 1, 3, 2], [8, 4, 6, 8], [7, 1, 2, 6], [10, 5, 6, 9], [6, 2, 4, 7]]
# Krippendorff (2011), "Computing Krippendorff's alpha-reliability": 4 observers x 12 units, with gaps.
N = np.nan
KRIPPENDORFF_2011 = [[1, 2, 3, 3, 2, 1, 4, 1, 2, N, N, N], [1, 2, 3, 3, 2, 2, 4, 1, 2, 5, N, 3],
                     [N, 3, 3, 3, 2, 3, 4, 2, 2, 5, 1, N], [1, 2, 3, 3, 2, 4, 4, 1, 2, 5, 1, N]]


def test_icc_shrout_fleiss_table():
    icc = icc_two_way(SHROUT_FLEISS)
    assert round(icc["icc2_1"], 2) == 0.29 and round(icc["icc2_k"], 2) == 0.62
    # The mean squares of their Table 3: BMS 11.24, JMS 32.49, EMS 1.02.
    assert (icc["bms"], icc["jms"], icc["ems"]) == pytest.approx((11.24, 32.49, 1.02), abs=0.005)
    with pytest.raises(ValueError):
        icc_two_way([[1, np.nan], [2, 3]])


def test_krippendorff_interval_worked_example():
    alpha = krippendorff_alpha_interval(KRIPPENDORFF_2011)
    assert round(alpha, 3) == 0.849
    assert alpha == pytest.approx(krippendorff.alpha(reliability_data=np.array(KRIPPENDORFF_2011),
                                                      level_of_measurement="interval"), rel=1e-9)


def test_perfect_agreement_and_package_cross_check(simulated):
    perfect = np.tile(np.arange(10.0), (4, 1))
    assert krippendorff_alpha_interval(perfect) == 1.0
    assert icc_two_way(perfect.T)["icc2_1"] == pytest.approx(1.0)
    result = agreement(matched(clean_ratings(simulated[0])))
    assert result["k_judges"] == 8 and result["n_targets_complete"] == result["n_targets"] == 48
    assert result["alpha_interval_rounded"] == pytest.approx(result["alpha_interval_rounded_krippendorff_pkg"],
                                                             rel=1e-9)
    assert abs(result["alpha_interval"] - result["alpha_interval_rounded"]) < 0.01
