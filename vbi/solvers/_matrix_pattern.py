"""The structure of a model's matrices, which the solvers exploit: whether one is diagonal, and which
entries are non-zero (a train's cars as blocks, the columns a row's sums can skip)."""
from __future__ import annotations

import numpy as np


def is_diagonal(A: np.ndarray) -> bool:
    """Whether a square matrix has no off-diagonal entries."""
    return not np.any(A - np.diag(np.diag(A)))


def nonzero_pattern(*A: np.ndarray) -> np.ndarray:
    """Where any of the matrices ``A`` (of one shape) has a non-zero entry (boolean)."""
    return np.any([a != 0 for a in A], axis=0)
