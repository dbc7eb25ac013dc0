"""Numbers as papers print them. Every p-value in the reports goes through ``format_p``."""
import math


def format_p(p, bare=False, floor=0.0):
    """'p = 0.5705' down to 1e-4; below that 'p < 1e-k', k the smallest power of ten above p ('p < 1e-63').

    Four decimals is the paper's own precision ("p = 0.5705"). A p that underflowed to 0 is reported against
    the smallest positive double, never as zero. ``floor`` is the accuracy limit of the method that computed p
    (Tukey's studentized-range tail is accurate to about 1e-12): below it, 'p < floor'.
    ``bare`` drops the leading 'p = ' for table cells.
    """
    if p is None or (isinstance(p, float) and math.isnan(p)):
        text = "= n/a"
    elif p < floor:
        text = f"< {floor:g}"
    elif p >= 1e-4:
        text = f"= {p:.4f}"
    else:
        text = f"< 1e-{math.ceil(-math.log10(max(p, 5e-324))) - 1}"
    if bare:
        return text[2:] if text.startswith("= ") else text
    return f"p {text}"


def format_f(f, df1, df2, p):
    """'F[7, 3992] = 46.85, p < 1e-63'."""
    return f"F[{_df(df1)}, {_df(df2)}] = {f:.2f}, {format_p(p)}"


def format_chi2(chi2, df, p):
    return f"\u03c7\u00b2({_df(df)}) = {chi2:.2f}, {format_p(p)}"


def format_ci(low, high, digits=2, percent=False):
    if percent:
        return f"[{100 * low:.1f}%, {100 * high:.1f}%]"
    return f"[{low:.{digits}f}, {high:.{digits}f}]"


def format_pct(x):
    return f"{100 * x:.1f}%"


def format_number(x, digits=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.{digits}f}"


def _df(df):
    return str(int(df)) if float(df).is_integer() else f"{df:.1f}"
