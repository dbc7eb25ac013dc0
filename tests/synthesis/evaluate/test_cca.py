import numpy as np
import pytest

from synthesis.evaluate.cca import first_canonical_correlation


def _orthonormal_columns(rng, t, k):
    """k centred, mutually orthogonal unit columns of length t."""
    x = rng.normal(size=(t, k))
    x -= x.mean(axis=0)
    q, _ = np.linalg.qr(x)
    return q


@pytest.mark.parametrize("theta", [0.0, 0.3, 0.9, 1.4])
def test_closed_form_angle(theta):
    # x spans {u1, u2}; y = [cos(theta) u1 + sin(theta) u3, u4]: the largest canonical correlation
    # is the cosine of the smallest principal angle, cos(theta).
    u = _orthonormal_columns(np.random.default_rng(1), 200, 4)
    x = np.column_stack([u[:, 0], u[:, 1]])
    y = np.column_stack([np.cos(theta) * u[:, 0] + np.sin(theta) * u[:, 2], u[:, 3]])
    assert first_canonical_correlation(x, y) == pytest.approx(np.cos(theta), abs=1e-12)


def test_one_dimensional_is_absolute_pearson():
    rng = np.random.default_rng(2)
    a = rng.normal(size=300)
    b = -0.5 * a + rng.normal(size=300)
    r = np.corrcoef(a, b)[0, 1]
    assert first_canonical_correlation(a, b) == pytest.approx(abs(r), abs=1e-12)


def test_multiple_correlation_for_one_target():
    # With a single y column, the first canonical correlation is the multiple correlation R of
    # the least-squares regression of y on x.
    rng = np.random.default_rng(3)
    x = rng.normal(size=(400, 3))
    y = x @ [0.5, -1.0, 0.2] + rng.normal(size=400)
    design = np.column_stack([np.ones(400), x])
    fitted = design @ np.linalg.lstsq(design, y, rcond=None)[0]
    r2 = 1 - np.sum((y - fitted) ** 2) / np.sum((y - y.mean()) ** 2)
    assert first_canonical_correlation(x, y) == pytest.approx(np.sqrt(r2), abs=1e-10)


def test_invariant_to_affine_maps_and_constant_or_duplicate_columns():
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=(250, 3)), rng.normal(size=(250, 2))
    y[:, 0] += x[:, 1]
    base = first_canonical_correlation(x, y)
    mixed = x @ rng.normal(size=(3, 3)) + 7.0
    padded = np.column_stack([mixed, np.full(250, 3.0), mixed[:, 0]])
    assert first_canonical_correlation(padded, 5 * y - 2) == pytest.approx(base, abs=1e-10)


def test_exact_linear_relation_is_one_and_constant_side_is_undefined():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(100, 4))
    assert first_canonical_correlation(x, x @ rng.normal(size=(4, 2))) == pytest.approx(1.0, abs=1e-12)
    assert np.isnan(first_canonical_correlation(x, np.ones((100, 3))))


def test_length_mismatch_is_an_error():
    with pytest.raises(ValueError, match="frames"):
        first_canonical_correlation(np.zeros((10, 2)) + np.arange(10)[:, None], np.arange(9.0))
