"""Quaternion algebra [w x y z] in plain NumPy, one value at a time: the oracle of test_so3.py for
the bound C++ math/so3 (dlomimic.so3). Written in the scalar-vector form (w, v), not as the
component expansion the C++ core and the benchmark's NumPy baseline use, so that it is an
independent statement of the same maths."""
import numpy as np


def qmul(a, b):
    """Hamilton product: (w1 w2 - v1.v2, w1 v2 + w2 v1 + v1 x v2)."""
    (w1, v1), (w2, v2) = (a[0], np.asarray(a[1:])), (b[0], np.asarray(b[1:]))
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def qconj(q):
    return np.concatenate([[q[0]], -np.asarray(q[1:])])


def qlog(q):
    """Rotation vector (shortest arc) of a unit quaternion: angle theta = 2 atan2(|v|, w) about
    v / |v|, with w >= 0 (q and -q are one rotation); 2 v / w near the identity."""
    q = -np.asarray(q) if q[0] < 0 else np.asarray(q)
    half_sine = np.linalg.norm(q[1:])
    if half_sine < 1e-12:
        return 2.0 * q[1:] / q[0]
    return 2.0 * np.arctan2(half_sine, q[0]) * q[1:] / half_sine


def qexp(r):
    """Unit quaternion of a rotation vector r (3,) [rad]: (cos(theta/2), sin(theta/2) r/theta)."""
    r = np.asarray(r, float)
    theta = np.linalg.norm(r)
    if theta < 1e-12:
        q = np.concatenate([[1.0], 0.5 * r])
        return q / np.linalg.norm(q)
    return np.concatenate([[np.cos(theta / 2)], np.sin(theta / 2) * r / theta])
