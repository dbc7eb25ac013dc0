import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from synthesis.features.headpose import euler_to_matrix, matrix_to_euler
from synthesis.smoothing import (
    euler_to_quat,
    interpolate_quaternions,
    output_length,
    quat_exp,
    quat_log,
    quat_mul,
    quat_to_euler,
    sign_consistent,
    slerp,
    smooth_eyebrow,
    smooth_head,
    squad,
    squad_tangents,
)


def random_keys(n, seed, spread=0.6):
    rng = np.random.default_rng(seed)
    rot = Rotation.from_rotvec(np.cumsum(rng.normal(0, spread, (n, 3)), axis=0))
    return rot.as_quat(scalar_first=True)


def axis_angle(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def test_euler_round_trip_and_axes():
    rng = np.random.default_rng(0)
    head = rng.uniform(-0.6, 0.6, (50, 3))
    np.testing.assert_allclose(quat_to_euler(euler_to_quat(head)), head, atol=1e-12)
    # the same rotation as the feature extractor's matrices
    rotated = Rotation.from_quat(euler_to_quat(head), scalar_first=True).as_matrix()
    np.testing.assert_allclose(rotated, euler_to_matrix(head), atol=1e-12)
    # a pure pitch is a rotation about x, a pure roll about z, a pure yaw about y
    for column, axis in [(0, [1, 0, 0]), (1, [0, 0, 1]), (2, [0, 1, 0])]:
        angles = np.zeros((1, 3))
        angles[0, column] = 0.3
        np.testing.assert_allclose(euler_to_quat(angles)[0], axis_angle(axis, 0.3), atol=1e-12)


def test_quaternion_product_matches_rotation_composition():
    a, b = random_keys(2, 1)
    expected = (Rotation.from_quat(a, scalar_first=True) * Rotation.from_quat(b, scalar_first=True))
    got = quat_mul(a, b)
    np.testing.assert_allclose(np.abs(np.dot(got, expected.as_quat(scalar_first=True))), 1.0, atol=1e-12)


def test_log_exp_inverse():
    q = sign_consistent(random_keys(20, 2))
    q[q[:, 0] < 0] *= -1
    np.testing.assert_allclose(quat_exp(quat_log(q)), q, atol=1e-12)


def test_slerp_known_values():
    q1 = np.array([1.0, 0, 0, 0])
    q2 = axis_angle([0, 0, 1], np.pi / 2)
    # halfway between identity and a 90 degree turn is a 45 degree turn about the same axis
    np.testing.assert_allclose(slerp(q1, q2, 0.5), axis_angle([0, 0, 1], np.pi / 4), atol=1e-12)
    np.testing.assert_allclose(slerp(q1, q2, 0.25), axis_angle([0, 0, 1], np.pi / 8), atol=1e-12)
    np.testing.assert_allclose(slerp(q1, q2, 0.0), q1, atol=1e-12)
    np.testing.assert_allclose(slerp(q1, q2, 1.0), q2, atol=1e-12)
    # identical ends: the small-angle branch returns the key
    np.testing.assert_allclose(slerp(q2, q2, 0.3), q2, atol=1e-12)


def test_slerp_equals_power_form():
    q1, q2 = sign_consistent(random_keys(2, 3))
    for mu in (0.1, 0.5, 0.8):
        power = quat_mul(q1, quat_exp(mu * quat_log(quat_mul(q1 * [1, -1, -1, -1], q2))))
        np.testing.assert_allclose(slerp(q1, q2, mu), power, atol=1e-12)


def test_sign_consistent_flips_to_previous_hemisphere():
    q = random_keys(10, 4, spread=0.3)
    flipped = q * np.where(np.arange(10) % 3 == 1, -1, 1)[:, None]
    fixed = sign_consistent(flipped)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) >= 0)
    np.testing.assert_allclose(np.abs(fixed), np.abs(q))


def test_squad_passes_through_keys_and_keeps_unit_norm():
    keys = sign_consistent(random_keys(8, 5))
    t = np.linspace(0, 7, 701)
    q = interpolate_quaternions(keys, t)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(q[::100], keys, atol=1e-12)


def test_squad_endpoint_values():
    q1, q2, s1, s2 = random_keys(4, 6)
    np.testing.assert_allclose(squad(q1, q2, s1, s2, 0.0), q1, atol=1e-12)
    np.testing.assert_allclose(squad(q1, q2, s1, s2, 1.0), q2, atol=1e-12)


def test_squad_is_c1_across_keyframes():
    keys = sign_consistent(random_keys(6, 7, spread=0.5))
    h = 1e-5
    for k in range(1, 5):
        before = (interpolate_quaternions(keys, [k - h])[0] - interpolate_quaternions(keys, [k - 2 * h])[0]) / h
        after = (interpolate_quaternions(keys, [k + 2 * h])[0] - interpolate_quaternions(keys, [k + h])[0]) / h
        scale = np.linalg.norm(before)
        assert np.linalg.norm(before - after) < 1e-3 * max(scale, 1e-3) + 1e-4
    # with the plain key as tangent (no squad tangents) the same path has a visible kink
    tangents = squad_tangents(keys)
    assert not np.allclose(tangents[1:-1], keys[1:-1])


def test_slerp_chain_is_not_c1():
    """The C1 test above can fail: piecewise slerp (squad with s = q) breaks at the keys."""
    keys = sign_consistent(random_keys(3, 8, spread=0.5))
    h = 1e-5

    def path(t):
        seg = min(int(np.floor(t)), 1)
        return slerp(keys[seg], keys[seg + 1], t - seg)

    before = (path(1 - h) - path(1 - 2 * h)) / h
    after = (path(1 + 2 * h) - path(1 + h)) / h
    assert np.linalg.norm(before - after) > 1e-2


def test_smooth_head_keeps_constant_and_keyframes():
    const = np.tile([0.1, -0.2, 0.3], (250, 1))
    np.testing.assert_allclose(smooth_head(const), const, atol=1e-12)

    rng = np.random.default_rng(9)
    head = np.cumsum(rng.normal(0, 0.01, (241, 3)), axis=0)
    out = smooth_head(head)
    assert out.shape == head.shape
    np.testing.assert_allclose(out[::12], head[::12], atol=1e-10)
    # between keys the path is smooth: second differences far below the raw signal's
    assert np.abs(np.diff(out, 2, axis=0)).max() < np.abs(np.diff(head, 2, axis=0)).max()


def test_squad_survives_quaternion_sign_flips():
    # a full uniform turn about a tilted axis: the keys' quaternions (canonicalised by the Euler
    # conversion) jump to the other hemisphere somewhere, yet the path is the exact uniform turn
    axis = np.array([1.0, 1.0, 1.0]) / np.sqrt(3)
    turn = Rotation.from_rotvec(np.linspace(0, 2 * np.pi, 121)[:, None] * axis)
    head = matrix_to_euler(turn.as_matrix())
    keys = euler_to_quat(head[::12])
    assert np.any(np.sum(keys[1:] * keys[:-1], axis=1) < 0)
    path = interpolate_quaternions(keys, np.arange(121) / 12)
    np.testing.assert_allclose(np.abs(np.sum(path * turn.as_quat(scalar_first=True), axis=1)), 1.0, atol=1e-12)


def test_smooth_eyebrow_passes_through_keys_and_keeps_constant():
    rng = np.random.default_rng(10)
    brow = rng.normal(0, 1, (121, 6))
    out = smooth_eyebrow(brow)
    assert out.shape == brow.shape
    np.testing.assert_allclose(out[::12], brow[::12], atol=1e-10)
    const = np.full((37, 6), 4.2)
    np.testing.assert_allclose(smooth_eyebrow(const), const)


def test_smooth_eyebrow_reproduces_cubic():
    # a not-a-knot cubic spline is exact for a cubic polynomial
    t = np.arange(241) / 120
    cubic = (t ** 3 - 2 * t ** 2 + t)[:, None] * np.ones((1, 6))
    np.testing.assert_allclose(smooth_eyebrow(cubic), cubic, atol=1e-10)


@pytest.mark.parametrize("n, fps_in, fps_out, expected", [
    (240, 120, 120, 240),
    (240, 120, 30, 60),
    (241, 120, 30, 60),      # 60.25 rounds down
    (242, 120, 30, 61),      # 60.5 rounds half up
    (100, 120, 25, 21),      # 20.83
    (1, 120, 30, 1),         # never empty
])
def test_output_length_rule(n, fps_in, fps_out, expected):
    assert output_length(n, fps_in, fps_out) == expected
    rng = np.random.default_rng(n)
    assert smooth_head(rng.normal(0, 0.1, (n, 3)), fps_in=fps_in, fps_out=fps_out).shape == (expected, 3)
    assert smooth_eyebrow(rng.normal(0, 1, (n, 6)), fps_in=fps_in, fps_out=fps_out).shape == (expected, 6)


def test_resampled_output_follows_the_same_path():
    rng = np.random.default_rng(11)
    head = np.cumsum(rng.normal(0, 0.01, (240, 3)), axis=0)
    at_120 = smooth_head(head, fps_out=120)
    at_30 = smooth_head(head, fps_out=30)
    np.testing.assert_allclose(at_30, at_120[::4], atol=1e-10)


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="pitch, roll, yaw"):
        smooth_head(np.zeros((10, 4)))
    with pytest.raises(ValueError, match="empty"):
        smooth_eyebrow(np.zeros((0, 6)))
