"""Small dense linear algebra for the control loop, without NumPy's per-call overhead on tiny arrays.

`np.cross` and `np.linalg.eigh` cost tens of microseconds on 3-vectors and 13x13 matrices, most of it
argument handling; the control tick calls them a dozen times, so these thin versions matter.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import lapack

_A = np.array([1, 2, 0])
_B = np.array([2, 0, 1])


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """a × b along the last axis (broadcasting), as np.cross."""
    return a[..., _A] * b[..., _B] - a[..., _B] * b[..., _A]


def sym_eig(M: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eigenvalues (ascending) and eigenvectors of a symmetric matrix (LAPACK dsyevd)."""
    w, V, info = lapack.dsyevd(M)
    if info != 0:  # not expected for a finite symmetric matrix; fall back to NumPy's checks and errors
        return np.linalg.eigh(M)
    return w, V
