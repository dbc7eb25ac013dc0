from evalsite.analysis.formatting import format_ci, format_f, format_p


def test_p_values_as_the_paper_prints_them():
    assert format_p(0.57052) == "p = 0.5705"
    assert format_p(0.0185) == "p = 0.0185"
    assert format_p(3.2e-64) == "p < 1e-63"
    assert format_p(1e-8) == "p < 1e-7"  # 1e-8 itself is not below 1e-8
    assert format_p(9.9e-9) == "p < 1e-8"
    assert format_p(0.0) == "p < 1e-323"
    assert format_p(float("nan")) == "p = n/a"
    assert format_p(1e-20, floor=1e-12) == "p < 1e-12"
    assert format_p(0.5705, bare=True) == "0.5705" and format_p(3e-64, bare=True) == "< 1e-63"


def test_f_and_intervals():
    assert format_f(46.853, 7, 3992, 3e-64) == "F[7, 3992] = 46.85, p < 1e-63"
    assert format_f(0.32, 1, 498, 0.5705) == "F[1, 498] = 0.32, p = 0.5705"
    assert format_ci(0.5399689, 0.6119648, percent=True) == "[54.0%, 61.2%]"
