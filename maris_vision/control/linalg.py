"""Small dense linear algebra for the control loop, without NumPy's per-call overhead on tiny arrays.

On 3-vectors and 13x13 matrices `np.cross`, `np.linalg.eigh`, `np.linalg.norm` and `np.clip` spend
much of their time handling arguments, and the control tick calls them dozens of times; these thin
versions compute the same numbers with less of it (docs/decisions.md: Thin linear algebra in the
control tick).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

_A = np.array([1, 2, 0])
_B = np.array([2, 0, 1])


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """a × b along the last axis (broadcasting), as np.cross."""
    return a[..., _A] * b[..., _B] - a[..., _B] * b[..., _A]


def norm(v: NDArray[np.float64]) -> float:
    """Euclidean norm of a vector, as np.linalg.norm computes it (the square root of v · v)."""
    return math.sqrt(v.dot(v))


def clip(x: NDArray[np.float64], lower: float | NDArray[np.float64], upper: float | NDArray[np.float64]) -> NDArray[np.float64]:
    """np.clip of an array as two ufuncs (min(max(x, lower), upper) is what np.clip computes; NaN stays NaN)."""
    return np.minimum(np.maximum(x, lower), upper)


def clip_scalar(x: float, lower: float, upper: float) -> float:
    """np.clip of one number (NaN stays NaN)."""
    return min(max(x, lower), upper)


def sym_eig(M: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eigenvalues (ascending) and eigenvectors of a symmetric matrix (LAPACK dsyevd)."""
    w, V, info = lapack.dsyevd(M)
    if info != 0:  # not expected for a finite symmetric matrix; fall back to NumPy's checks and errors
        return np.linalg.eigh(M)
    return w, V
