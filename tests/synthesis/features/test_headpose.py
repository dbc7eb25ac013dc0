"""Arun's rotation recovery and the Euler convention, on known answers."""
import numpy as np
import pytest

from synthesis.corpus import face_geometry
from synthesis.corpus.base import MARKERS
from synthesis.features.headpose import NOSE, arun_rotation, euler_to_matrix, head_pose, matrix_to_euler


def random_angles(rng, n):
    return np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(-3.0, 3.0, n), rng.uniform(-1.5, 1.5, n)])


def test_euler_matrix_euler_is_identity():
    angles = random_angles(np.random.default_rng(0), 500)
    np.testing.assert_allclose(matrix_to_euler(euler_to_matrix(angles)), angles, atol=1e-12)


def test_matrices_are_rotations_with_the_documented_factor_order():
    angles = random_angles(np.random.default_rng(1), 50)
    rot = euler_to_matrix(angles)
    np.testing.assert_allclose(rot @ np.swapaxes(rot, 1, 2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
    p, r, y = angles[7]
    rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    np.testing.assert_allclose(rot[7], rz @ ry @ rx, atol=1e-12)


def test_convention_matches_the_synthetic_generator():
    angles = random_angles(np.random.default_rng(2), 20)
    degrees = np.degrees(angles)
    expected = face_geometry.rotation_matrices(degrees[:, 0], degrees[:, 1], degrees[:, 2])
    np.testing.assert_allclose(euler_to_matrix(angles), expected, atol=1e-12)


def test_known_rotation_and_translation_are_recovered_to_1e_9():
    rng = np.random.default_rng(3)
    face = face_geometry.neutral_face()
    angles = random_angles(rng, 40) * 0.5
    raw = np.einsum("tij,nj->tni", euler_to_matrix(angles), face) + rng.normal(0, 200, (40, 1, 3))
    np.testing.assert_allclose(head_pose(raw, face), angles, atol=1e-9)


def test_missing_markers_are_ignored_and_no_nose_gives_nan():
    rng = np.random.default_rng(4)
    face = face_geometry.neutral_face()
    angles = random_angles(rng, 5) * 0.3
    raw = np.einsum("tij,nj->tni", euler_to_matrix(angles), face)
    raw[1, MARKERS.index("LHD")] = np.nan
    raw[2, MARKERS.index("TNOSE")] = np.nan
    raw[3, NOSE] = np.nan
    got = head_pose(raw, face)
    np.testing.assert_allclose(np.delete(got, 3, axis=0), np.delete(angles, 3, axis=0), atol=1e-9)
    assert np.isnan(got[3]).all()


def test_arun_with_all_markers_and_rotation_direction():
    rng = np.random.default_rng(5)
    ref = rng.normal(size=(53, 3))
    rot = euler_to_matrix([0.3, -0.2, 0.5])
    moving = ref @ rot            # rows m = rot^T r: the frame's markers
    np.testing.assert_allclose(arun_rotation(moving, ref), rot, atol=1e-12)
    np.testing.assert_allclose(arun_rotation(moving, ref) @ moving[0], ref[0], atol=1e-12)


def test_reflection_fix_gives_the_best_proper_rotation():
    # Mirrored markers: the best orthogonal matrix is a reflection (det -1), which the fix must avoid.
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(6)
    ref = rng.normal(size=(12, 3)) * np.array([3.0, 2.0, 1.0])
    mirrored = ref * np.array([-1.0, 1.0, 1.0])
    u, _, vt = np.linalg.svd(mirrored.T @ ref)
    assert np.linalg.det(vt.T @ u.T) == pytest.approx(-1.0)
    rot = arun_rotation(mirrored, ref)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    best, _ = Rotation.align_vectors(ref, mirrored)     # scipy's independent Kabsch solution
    np.testing.assert_allclose(rot, best.as_matrix(), atol=1e-9)
