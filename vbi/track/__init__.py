"""Track and road vertical irregularity profiles: one module per profile type (``track.type``),
found by name (:data:`PROFILES`); a module defines ``KEYS`` (its configuration keys) and
``build(node) -> Profile``.

Sign convention: ``r(x)`` is the deviation of the running surface, **positive downward** (a dip),
like every vertical displacement in the package; ``r'`` and ``r''`` are its derivatives with
respect to the longitudinal coordinate ``x`` [m].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..registry import Registry
from ..validate import Node

PROFILES = Registry("track profile type", "track", __name__, ("build",), default="smooth")


def _empty() -> np.ndarray:
    a = np.zeros(0)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Profile:
    """Periodic irregularity profile sampled on a uniform grid over one period.

    Attributes
    ----------
    x_grid : numpy.ndarray
        Grid ``k * period / n`` for ``k = 0 .. n-1`` (m), covering ``[0, period)``.
    r, dr, ddr : numpy.ndarray
        Profile (m, positive downward), slope ``r'`` (-) and curvature ``r''`` (1/m)
        on ``x_grid``.
    period : float
        Period (sampling length ``L_s``) in m.
    track_class, seed : class key of its PSD family (an int or a name) and seed, or None
        Generation parameters (``None`` for the smooth profile).
    omegas, amplitudes, phases : numpy.ndarray
        Harmonics ``Omega_n`` (rad/m), ``A_n`` (m), ``phi_n`` (rad); empty for smooth.
    """

    x_grid: np.ndarray
    r: np.ndarray
    dr: np.ndarray
    ddr: np.ndarray
    period: float
    track_class: int | str | None = None
    seed: int | None = None
    omegas: np.ndarray = field(default_factory=_empty)
    amplitudes: np.ndarray = field(default_factory=_empty)
    phases: np.ndarray = field(default_factory=_empty)

    def __post_init__(self) -> None:
        n = self.x_grid.shape[0] if self.x_grid.ndim == 1 else -1
        if n < 2 or any(a.shape != (n,) for a in (self.r, self.dr, self.ddr)):
            raise ValueError("Profile: x_grid, r, dr, ddr must be 1-D arrays of equal length >= 2")
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise ValueError(f"Profile.period = {self.period!r}: must be a finite number > 0")

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Profile and derivatives at arbitrary positions.

        Parameters
        ----------
        x : array_like
            Longitudinal positions (m), any real value (wrapped modulo ``period``).

        Returns
        -------
        r, dr, ddr : numpy.ndarray
            ``r(x)``, ``r'(x)``, ``r''(x)`` by linear interpolation on the periodic
            grid, each with the shape of ``x``.
        """
        x = np.asarray(x, dtype=float)
        m = self.r.shape[0]
        u = np.mod(x, self.period) * (m / self.period)
        fl = np.floor(u)
        f = u - fl
        # mod may round up to exactly `period` (u == m); `% m` maps it to index 0
        i = np.where(np.isfinite(fl), fl, 0.0).astype(np.intp) % m
        j = (i + 1) % m
        out = []
        for a in (self.r, self.dr, self.ddr):
            ai = a[i]
            out.append(ai + f * (a[j] - ai))
        return out[0], out[1], out[2]

    @property
    def omega_max(self) -> float:
        """Highest spatial angular frequency in the profile [rad/m] (0 for a smooth track): at
        speed v it excites the vehicle at ``v omega_max / 2 pi`` Hz."""
        return float(np.max(self.omegas)) if self.omegas.size else 0.0

    @property
    def variance(self) -> float:
        """Mean of ``r**2`` over the grid (m^2); equals ``sum(A_n**2)/2`` exactly."""
        return float(np.mean(np.square(self.r)))



def readonly(*arrays: np.ndarray) -> None:
    """Mark arrays read-only (cached profiles are shared between runs)."""
    for a in arrays:
        a.setflags(write=False)


def build_profile(cfg: dict) -> Profile:
    """The validated irregularity profile of a plain run configuration (``cfg["track"]``)."""
    node = Node(cfg.get("track"), "track")
    return PROFILES.select(node).build(node)
