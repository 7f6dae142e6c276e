"""Type stubs of dlomimic._core.so3 (cpp/bindings/bind_so3.cpp): quaternions [w x y z] (4,) or (n, 4),
rotation vectors (3,) or (n, 3), matrices (3, 3) or (n, 3, 3)."""
from __future__ import annotations

from typing import Any, Optional, Union, overload

import numpy as np
import numpy.typing as npt



FloatArray = npt.NDArray[np.float64]
ArrayLike = Union[npt.ArrayLike, float]

def conjugate(q: ArrayLike) -> FloatArray: ...

def exp(rotation_vector: ArrayLike) -> FloatArray: ...

def from_matrix(R: ArrayLike) -> FloatArray: ...

def log(q: ArrayLike) -> FloatArray: ...

def multiply(a: ArrayLike, b: ArrayLike) -> FloatArray: ...

def orientation_error(q: ArrayLike, q_d: ArrayLike) -> FloatArray: ...

def rotate(q: ArrayLike, v: ArrayLike) -> FloatArray: ...

def slerp(q0: ArrayLike, q1: ArrayLike, s: float) -> FloatArray: ...

def to_matrix(q: ArrayLike) -> FloatArray: ...
