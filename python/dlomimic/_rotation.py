"""Rotation helpers shared by modules that must stay light (no OpenCV, no simulator)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["quat_from_matrix"]


def quat_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [w x y z] of a rotation matrix (Shepperd's method on the largest diagonal
    term); the sign is the one the method gives (w may be negative)."""
    t = np.trace(R)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.asarray(q)
    return q / np.linalg.norm(q)
