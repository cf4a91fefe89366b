"""Perfectly smooth track: ``r = r' = r'' = 0`` everywhere."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..validate import Node
from . import Profile

KEYS: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Smooth(Profile):
    """The smooth running surface: zeros of the shape of ``x`` (no grid to interpolate)."""

    track_class = None
    seed = None

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        shape = np.shape(x)
        return np.zeros(shape), np.zeros(shape), np.zeros(shape)

    def table(self, x: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(x) + (3,))

    @property
    def omega_max(self) -> float:
        return 0.0


@lru_cache(maxsize=1)
def smooth_profile() -> Smooth:
    """Perfectly smooth track: ``r = r' = r'' = 0`` everywhere."""
    return Smooth()


def build(node: Node) -> Smooth:
    return smooth_profile()
