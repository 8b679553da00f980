"""LAPACK called directly for the small matrices of the 500 Hz loop and of grasp planning.

numpy.linalg's wrappers (argument checks, an error-state context, a gufunc's set-up) cost far
more than the 6×6 work itself: ~20 µs against ~5 µs for eigh, ~5 µs against ~1 µs for solve.
These call the same LAPACK routines numpy calls (dsyevd on the lower triangle, dgesv), from
scipy (already a dependency), and give the same results bit for bit
(tests/twin/test_fast_paths.py); failures raise numpy's LinAlgError as numpy's functions do.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack


def eigh(a) -> tuple[np.ndarray, np.ndarray]:
    """np.linalg.eigh(a) of a symmetric matrix: (eigenvalues ascending, eigenvectors as columns).
    The vectors come back in numpy's C layout, so products with them sum in the same order."""
    w, v, info = lapack.dsyevd(a, compute_v=1, lower=1)
    if info > 0:
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    return w, np.ascontiguousarray(v)


def solve(a, b) -> np.ndarray:
    """np.linalg.solve(a, b) for a square a and a vector b."""
    _, _, x, info = lapack.dgesv(a, b)
    if info > 0:
        raise np.linalg.LinAlgError("Singular matrix")
    return x
