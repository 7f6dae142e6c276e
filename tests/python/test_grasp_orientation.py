import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import dlomimic


def paper_grasp(R_ref, n):
    """Sec. IV-A-5 written out: flip n against n', s = normalised projection of s', a = n x s."""
    n = n / np.linalg.norm(n)
    if n @ R_ref[:, 0] < 0:
        n = -n
    s = R_ref[:, 1] - (R_ref[:, 1] @ n) * n
    s /= np.linalg.norm(s)
    return np.column_stack([n, s, np.cross(n, s)])


def test_matches_the_paper_formula_and_is_a_rotation_with_first_column_n():
    rng = np.random.default_rng(6)
    for R_ref in Rotation.random(30, random_state=6).as_matrix():
        n = R_ref[:, 0] + rng.normal(scale=0.5, size=3)
        R = dlomimic.core.grasp_orientation(R_ref, n)
        np.testing.assert_allclose(R, paper_grasp(R_ref, n), atol=1e-12)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        sign = 1.0 if n @ R_ref[:, 0] >= 0 else -1.0  # the flip of Sec. IV-A-5
        np.testing.assert_allclose(R[:, 0], sign * n / np.linalg.norm(n), atol=1e-12)


def test_closest_closing_axis_against_brute_force_over_the_angle_about_n():
    rng = np.random.default_rng(7)
    angles = np.linspace(0, 2 * np.pi, 7200, endpoint=False)
    for R_ref in Rotation.random(10, random_state=7).as_matrix():
        n = R_ref[:, 0] + rng.normal(scale=0.4, size=3)
        R = dlomimic.core.grasp_orientation(R_ref, n)
        # All rotations with first column n: R rotated about n by every angle.
        candidates_s = np.cos(angles)[:, None] * R[:, 1] + np.sin(angles)[:, None] * R[:, 2]
        best = candidates_s[np.argmax(candidates_s @ R_ref[:, 1])]
        assert np.arccos(np.clip(best @ R[:, 1], -1, 1)) < 2 * np.pi / 7200 + 1e-9


def test_geodesically_closest_when_n_stays_in_the_reference_n_s_plane():
    R_ref = Rotation.from_rotvec([0.2, -0.5, 0.9]).as_matrix()
    n = np.cos(0.3) * R_ref[:, 0] + np.sin(0.3) * R_ref[:, 1]
    R = dlomimic.core.grasp_orientation(R_ref, n)
    angles = np.linspace(0, 2 * np.pi, 3600, endpoint=False)
    about_n = Rotation.from_rotvec(angles[:, None] * n).as_matrix()
    traces = [np.trace(R_ref.T @ (A @ R)) for A in about_n]
    assert np.trace(R_ref.T @ R) >= max(traces) - 1e-9


def test_flips_n_pointing_against_the_reference_axis():
    R = dlomimic.core.grasp_orientation(np.eye(3), np.array([-1.0, 0.2, 0.0]))
    assert R[0, 0] > 0


def test_degenerate_case_keeps_the_approach_axis():
    R = dlomimic.core.grasp_orientation(np.eye(3), np.array([0.0, 2.0, 0.0]))  # n || s'
    np.testing.assert_allclose(R, np.column_stack([[0, 1, 0], [-1, 0, 0], [0, 0, 1]]), atol=1e-12)


@pytest.mark.parametrize("R_ref, n, message", [
    (2 * np.eye(3), np.array([1.0, 0, 0]), "R_ref must be a rotation matrix"),
    (np.diag([1.0, 1.0, -1.0]), np.array([1.0, 0, 0]), "R_ref must be a rotation matrix"),
    (np.eye(3), np.zeros(3), r"n must be a finite non-zero 3-vector, got \[0 0 0\]"),
    (np.eye(2), np.zeros(3), r"R_ref must have shape \(3, 3\), got \(2, 2\)"),
])
def test_invalid_input(R_ref, n, message):
    with pytest.raises(dlomimic.ParameterError, match=message):
        dlomimic.core.grasp_orientation(R_ref, n)
