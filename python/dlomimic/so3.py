"""SO(3) on unit quaternions ``[w x y z]`` (MuJoCo's order, the tail of a ``(7,)`` pose): the C++
``math/so3`` bound as ``dlomimic._core.so3``, the one quaternion implementation of the package.

Each function takes one value (``(4,)`` quaternion, ``(3,)`` rotation vector, ``(3, 3)`` matrix)
or n of them (``(n, 4)``, ``(n, 3)``, ``(n, 3, 3)``) and returns new arrays::

    from dlomimic import so3
    q = so3.exp([0.0, 0.0, 0.5])          # 0.5 rad about z
    so3.rotate(q, [1.0, 0.0, 0.0])        # (3,)
    so3.multiply(q, so3.conjugate(q))     # identity
    so3.from_matrix(so3.to_matrix(q))     # q (up to sign)
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from ._core import so3 as _so3

__all__ = ["multiply", "conjugate", "rotate", "log", "exp", "from_matrix", "to_matrix", "orientation_error",
           "slerp", "pose_matrix"]

multiply = _so3.multiply
conjugate = _so3.conjugate
rotate = _so3.rotate
log = _so3.log
exp = _so3.exp
from_matrix = _so3.from_matrix
to_matrix = _so3.to_matrix
orientation_error = _so3.orientation_error
slerp = _so3.slerp


def pose_matrix(pose: Sequence[float]) -> np.ndarray:
    """(4, 4) homogeneous transform of a pose ``(7,)`` ``[x y z qw qx qy qz]``."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (7,) or not np.all(np.isfinite(pose)):
        raise ValueError(f"expected a finite pose of shape (7,), got shape {pose.shape}")
    transform = np.eye(4)
    transform[:3, :3] = to_matrix(pose[3:])
    transform[:3, 3] = pose[:3]
    return transform
