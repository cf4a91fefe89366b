"""Perfectly smooth track: ``r = r' = r'' = 0`` everywhere."""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..validate import Node
from . import Profile, readonly

KEYS: tuple[str, ...] = ()


@lru_cache(maxsize=1)
def smooth_profile() -> Profile:
    """Perfectly smooth track: ``r = r' = r'' = 0`` everywhere.

    Returns
    -------
    Profile
        Two-point zero grid with nominal period 1 m; ``evaluate`` returns zeros
        of the shape of ``x``.
    """
    x = np.array([0.0, 0.5])
    r, dr, ddr = np.zeros(2), np.zeros(2), np.zeros(2)
    readonly(x, r, dr, ddr)
    return Profile(x_grid=x, r=r, dr=dr, ddr=ddr, period=1.0, track_class=None, seed=None)



def build(node: Node) -> Profile:
    return smooth_profile()
