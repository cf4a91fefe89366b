"""The interface of a track profile (:class:`Profile`), the sum of profiles (:class:`SumProfile`,
``track.add``), and what the profile types share: read-only arrays, the checks of a feature's
fields and of its place on the wheels' path.

Sign convention: ``r(x)`` is the deviation of the running surface, **positive downward** (a dip);
``r'`` and ``r''`` are its derivatives with respect to ``x`` [m], measured from the bridge entrance.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..bounds import MAX_FEATURE_HEIGHT
from ..validate import ConfigError, check_number

#: The range of a bump's, ramp's or step's height [m] (:data:`vbi.bounds.MAX_FEATURE_HEIGHT`).
HEIGHT = {"ge": -MAX_FEATURE_HEIGHT, "le": MAX_FEATURE_HEIGHT}


@dataclass(frozen=True, eq=False)
class Profile(ABC):
    """A vertical profile of the running surface, what the contact geometry reads.

    Attributes
    ----------
    run_in : float
        Length [m] the vehicle runs before the bridge entrance (``track.run_in``, >= 0).
    smoothness : float
        Order of the lowest derivative of ``r`` that jumps somewhere: 0 for a step, 1 for a
        ramp (``r'`` jumps), 2 for a cosine bump (``r''`` jumps), ``math.inf`` when ``r``,
        ``r'`` and ``r''`` are continuous.
    """

    run_in: float = field(default=0.0, kw_only=True)
    smoothness: ClassVar[float] = math.inf

    @abstractmethod
    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``r(x)`` [m], ``r'(x)`` [-] and ``r''(x)`` [1/m] at positions ``x`` [m] (any real values,
        any shape); each result has the shape of ``x``."""

    def table(self, x: np.ndarray) -> np.ndarray:
        """``r, r', r''`` at positions ``x`` stacked on a last axis of 3 (the contact tables)."""
        return np.stack(self.evaluate(x), axis=-1)

    @property
    @abstractmethod
    def omega_max(self) -> float:
        """Highest spatial angular frequency the time step must resolve [rad/m]: at speed v it
        excites the vehicle at ``v omega_max / 2 pi`` Hz."""

    @property
    def variance(self) -> float:
        """Variance of the random (PSD) part of the profile [m^2]; 0 for a deterministic one."""
        return 0.0

    def check_run(self, x_min: float, x_max: float) -> None:  # noqa: B027 - optional: accepts every run
        """Raise :class:`~vbi.validate.ConfigError` if the profile cannot serve wheels travelling
        over ``[x_min, x_max]`` [m] (a measured file too short, a feature off the path)."""


@dataclass(frozen=True, eq=False)
class SumProfile(Profile):
    """The sum of profiles: a main profile and those of ``track.add``.

    ``r``, ``r'``, ``r''`` are summed; ``omega_max`` is the largest of the parts', ``variance``
    the sum of their random (PSD) variances, ``smoothness`` the lowest; ``check_run`` checks
    every part.

    Attributes
    ----------
    parts : tuple of Profile
        The main profile first, then the added ones in their order.
    """

    parts: tuple[Profile, ...]

    def __post_init__(self) -> None:
        if not self.parts or not all(isinstance(p, Profile) for p in self.parts):
            raise ValueError("SumProfile.parts: must be a non-empty tuple of profiles")

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r, dr, ddr = self.parts[0].evaluate(x)
        for part in self.parts[1:]:
            a, b, c = part.evaluate(x)
            r, dr, ddr = r + a, dr + b, ddr + c
        return r, dr, ddr

    @property
    def omega_max(self) -> float:
        return max(p.omega_max for p in self.parts)

    @property
    def variance(self) -> float:
        return sum(p.variance for p in self.parts)

    @property
    def smoothness(self) -> float:
        return min(p.smoothness for p in self.parts)

    def check_run(self, x_min: float, x_max: float) -> None:
        for p in self.parts:
            p.check_run(x_min, x_max)


def readonly(*arrays: np.ndarray) -> None:
    """Mark arrays read-only (cached profiles are shared between runs)."""
    for a in arrays:
        a.setflags(write=False)


def path_message(x_min: float, x_max: float) -> str:
    """The wheels' path in messages of :meth:`Profile.check_run`."""
    return f"the wheels' path [{x_min:.6g}, {x_max:.6g}] m (x from the bridge entrance)"


def check_field(profile: Profile, name: str, **rng) -> None:
    """Check a numeric field of a frozen profile (:func:`~vbi.validate.check_number`, the message
    names ``<profile.prefix>.<name>``) and store it as a float."""
    object.__setattr__(profile, name, check_number(f"{profile.prefix}.{name}", getattr(profile, name), **rng))


def check_feature(what: str, keys: str, a: float, b: float, x_min: float, x_max: float) -> None:
    """Raise ConfigError if a feature spanning ``[a, b]`` [m] lies wholly outside the wheels' path
    ``[x_min, x_max]`` (touching an end counts as outside: no wheel travels over it)."""
    if b <= x_min or a >= x_max:
        hint = "; track.run_in starts the vehicle further before the bridge" if b <= x_min else ""
        raise ConfigError(f"{keys}: the {what} lies wholly outside {path_message(x_min, x_max)}, so no wheel "
                          f"meets it; place it on the path{hint}")
