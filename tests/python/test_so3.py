"""dlomimic.so3 (the C++ math/so3 bound) against the NumPy oracle (so3_reference) and SciPy on
random inputs; quaternions [w x y z]."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import dlomimic
from dlomimic import so3
from so3_reference import qconj, qexp, qlog, qmul

RNG = np.random.default_rng(12)


def random_quaternions(n):
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def scipy_wxyz(rotation):
    return np.roll(rotation.as_quat(), 1, axis=-1)


def test_product_conjugate_and_rotation_match_the_numpy_oracle():
    a, b = random_quaternions(200), random_quaternions(200)
    np.testing.assert_allclose(so3.multiply(a, b), [qmul(x, y) for x, y in zip(a, b)], atol=1e-15)
    np.testing.assert_allclose(so3.multiply(a[0], b[0]), qmul(a[0], b[0]), atol=1e-15)
    np.testing.assert_allclose(so3.multiply(a[0], b), [qmul(a[0], y) for y in b], atol=1e-15)  # broadcast
    np.testing.assert_allclose(so3.conjugate(a), [qconj(x) for x in a], atol=0)
    v = RNG.normal(size=(200, 3))
    expected = Rotation.from_quat(np.roll(a, -1, axis=1)).apply(v)
    np.testing.assert_allclose(so3.rotate(a, v), expected, atol=1e-14)
    np.testing.assert_allclose(so3.rotate(a[3], v[3]), expected[3], atol=1e-14)


def test_log_and_exp_match_the_numpy_oracle_and_scipys_rotation_vector():
    q = random_quaternions(200)
    r = so3.log(q)
    np.testing.assert_allclose(r, [qlog(x) for x in q], atol=1e-12)
    np.testing.assert_allclose(so3.log(-q), r, atol=1e-12)  # shortest arc: q and -q are one rotation
    np.testing.assert_allclose(so3.exp(r), [qexp(x) for x in r], atol=1e-15)
    back = so3.exp(r)
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(so3.exp(np.zeros(3)), [1.0, 0.0, 0.0, 0.0], atol=0)


def test_log_and_exp_are_scipys_rotation_vector_maps():
    """Direction and magnitude, independently of the project's own mirror: so3.log is SciPy's
    as_rotvec (the shortest arc, angle in [0, pi], for q and -q alike) and so3.exp its from_rotvec
    (w = cos(|r| / 2), also beyond pi); SciPy's quaternions are [x y z w]."""
    q = random_quaternions(300)  # w of either sign
    expected = Rotation.from_quat(np.roll(q, -1, axis=1)).as_rotvec()
    np.testing.assert_allclose(so3.log(q), expected, atol=1e-12)
    np.testing.assert_allclose(so3.log(-q), expected, atol=1e-12)
    np.testing.assert_allclose(so3.log(q[0]), expected[0], atol=1e-12)
    axes = RNG.normal(size=(306, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    # Random angles up to 2 pi, and the edges: zero, tiny (series expansions), either side of pi, 3 pi.
    angles = np.r_[RNG.uniform(0.0, 2.0 * np.pi, 300), 0.0, 1e-10, 1e-6, np.pi - 1e-6, np.pi + 1e-6, 3.0 * np.pi]
    r = axes * angles[:, None]
    np.testing.assert_allclose(so3.exp(r), scipy_wxyz(Rotation.from_rotvec(r)), atol=1e-15)
    np.testing.assert_allclose(so3.exp(r[7]), scipy_wxyz(Rotation.from_rotvec(r[7])), atol=1e-15)
    # Below pi, log inverts exp.
    inside = angles < np.pi
    np.testing.assert_allclose(so3.log(so3.exp(r[inside])), r[inside], atol=1e-9)


def test_matrix_conversions_are_scipys_to_the_last_bit():
    rotations = Rotation.random(500, random_state=3)
    R = rotations.as_matrix()
    q = so3.from_matrix(R)
    assert q.shape == (500, 4)
    for i in range(len(R)):
        # SciPy's quaternion (normalised by SciPy), normalised once more: what perception computed
        # before the binding, so executions repeat to the last bit.
        single = scipy_wxyz(Rotation.from_matrix(R[i]))
        np.testing.assert_array_equal(q[i], single / np.linalg.norm(single))
        np.testing.assert_array_equal(so3.from_matrix(R[i]), q[i])
    np.testing.assert_allclose(so3.to_matrix(q), R, atol=1e-15)
    np.testing.assert_allclose(so3.to_matrix(2.0 * q[0]), R[0], atol=1e-15)  # normalised first


def test_slerp_and_orientation_error():
    q0, q1 = random_quaternions(2)
    np.testing.assert_allclose(np.abs(so3.slerp(q0, q1, 1.0) @ q1), 1.0, atol=1e-12)
    half = so3.slerp(q0, q1, 0.5)
    e0, e1 = so3.orientation_error(half, q0), so3.orientation_error(q1, half)
    np.testing.assert_allclose(np.linalg.norm(e0), np.linalg.norm(e1), atol=1e-12)
    np.testing.assert_allclose(so3.orientation_error(q1, q0), qlog(qmul(q1, qconj(q0))), atol=1e-12)


def test_bad_shapes_name_the_function_and_argument():
    with pytest.raises(dlomimic.ParameterError, match=r"^so3.multiply: a must have shape \(4,\) or \(n, 4\), got \(3,\)$"):
        so3.multiply(np.zeros(3), np.zeros(4))
    with pytest.raises(dlomimic.ParameterError, match=r"^so3.multiply: a and b must have the same number of rows, got \(2, 4\) and \(3, 4\)$"):
        so3.multiply(np.zeros((2, 4)), np.zeros((3, 4)))
    with pytest.raises(dlomimic.ParameterError, match=r"^so3.from_matrix: R must have shape \(3, 3\) or \(n, 3, 3\), got \(4, 4\)$"):
        so3.from_matrix(np.eye(4))
    with pytest.raises(dlomimic.ParameterError, match=r"^so3.to_matrix: q must be a non-zero quaternion"):
        so3.to_matrix(np.zeros(4))
    with pytest.raises(dlomimic.ParameterError, match=r"^so3.slerp: q1 must have shape \(4,\), got \(2, 4\)$"):
        so3.slerp(np.array([1.0, 0, 0, 0]), np.zeros((2, 4)), 0.5)


def test_every_python_caller_uses_the_bound_module():
    """No quaternion arithmetic of its own left in the package (benchmarks/numpy_baseline is the NumPy
    baseline that `dlomimic bench core` times, so it must not call the core;
    operator._grasp_matrix_quaternion is the one documented exception, kept so that recorded
    demonstrations reproduce bit for bit)."""
    from pathlib import Path

    package = Path(dlomimic.__file__).parent
    for path in package.rglob("*.py"):
        if path.name in ("numpy_baseline.py", "so3.py"):
            continue
        text = path.read_text()
        assert "scipy.spatial.transform" not in text, path
        assert "def _quat" not in text and "1 - 2 * (y * y + z * z)" not in text, path
