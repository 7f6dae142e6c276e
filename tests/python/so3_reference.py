"""Quaternion algebra [w x y z] in plain NumPy, one value at a time: the oracle of test_so3.py for
the bound C++ math/so3 (dlomimic.so3)."""
import numpy as np


def qmul(a, b):
    """Hamilton product of quaternions [w x y z]."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def qconj(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def qlog(q):
    """Rotation vector (shortest arc) of a unit quaternion [w x y z]."""
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    if s < 1e-12:
        return 2.0 * q[1:] / q[0]
    return q[1:] * (2.0 * np.arctan2(s, q[0]) / s)


def qexp(r):
    """Unit quaternion [w x y z] of a rotation vector r (3,) [rad]."""
    angle = np.linalg.norm(r)
    if angle < 1e-12:
        q = np.concatenate([[1.0], 0.5 * r])
        return q / np.linalg.norm(q)
    return np.concatenate([[np.cos(0.5 * angle)], r * (np.sin(0.5 * angle) / angle)])
