"""The periodic profile sampled on a uniform grid (:class:`GridProfile`: the PSD profiles and the
smooth track), evaluated through the quintic Hermite interpolant of ``r, r', r''`` (compiled)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..newmark import LOOP_MATH
from ._profile import Profile, readonly


def _empty() -> np.ndarray:
    a = np.zeros(0)
    a.setflags(write=False)
    return a


@njit(cache=True)
def _finite_range(x):
    """The lowest and highest finite value of ``x`` (inf, -inf if there is none)."""
    lo, hi = np.inf, -np.inf
    for k in range(x.size):
        if np.isfinite(x[k]):
            lo = min(lo, x[k])
            hi = max(hi, x[k])
    return lo, hi


@njit(cache=True, fastmath=LOOP_MATH)
def _cell_polynomials(r_grid, dr_grid, ddr_grid, period, c_lo, n_c):
    """The quintic Hermite interpolant of (r, r', r'') on the periodic grid in cells ``c_lo`` to
    ``c_lo + n_c - 1`` (numbered without wrapping), each as its coefficients (n_c, 6) in the
    cell coordinate t: ``y0 + d0 t + b2 t^2 + a3 t^3 + a4 t^4 + a5 t^5``."""
    m = r_grid.shape[0]
    h = period / m
    poly = np.empty((n_c, 6))
    for c in range(n_c):
        i = (c_lo + c) % m
        j = i + 1 if i + 1 < m else 0
        y0 = r_grid[i]
        dy = r_grid[j] - y0
        d0, d1 = h * dr_grid[i], h * dr_grid[j]          # derivatives in the cell coordinate t
        c0, c1 = h * h * ddr_grid[i], h * h * ddr_grid[j]
        poly[c, 0] = y0
        poly[c, 1] = d0
        poly[c, 2] = 0.5 * c0
        poly[c, 3] = 10.0 * dy - 6.0 * d0 - 4.0 * d1 - 1.5 * c0 + 0.5 * c1
        poly[c, 4] = -15.0 * dy + 8.0 * d0 + 7.0 * d1 + 1.5 * c0 - c1
        poly[c, 5] = 6.0 * dy - 3.0 * d0 - 3.0 * d1 - 0.5 * c0 + 0.5 * c1
    return poly


@njit(cache=True, fastmath=LOOP_MATH)
def _horner(x, poly, c_lo, m, inv_h, out):
    """(r, r', r'') at ``x`` into ``out`` (n, 3) from the polynomials ``poly`` of the cells
    ``c_lo`` to ``c_lo + len(poly) - 1`` (:func:`_cell_polynomials`), which hold every position's
    cell, or of all ``m`` cells of a period; ``inv_h`` = m / period."""
    n_c = poly.shape[0]
    inv_h2 = inv_h * inv_h
    for k in range(x.size):
        xk = x[k]
        if not np.isfinite(xk):
            out[k, 0] = out[k, 1] = out[k, 2] = np.nan
            continue
        u = xk * inv_h
        fl = np.floor(u)
        t = u - fl
        c = int(fl) - c_lo
        if c < 0 or c >= n_c:
            if n_c < m:              # the caller's window must hold every position's cell
                raise IndexError("a position outside the profile's cell window")
            c %= m
            if c < 0:
                c += m
        y0, d0, b2, a3, a4, a5 = poly[c, 0], poly[c, 1], poly[c, 2], poly[c, 3], poly[c, 4], poly[c, 5]
        # Horner's rule: a third of the operations of the Hermite basis written out
        out[k, 0] = ((((a5 * t + a4) * t + a3) * t + b2) * t + d0) * t + y0
        out[k, 1] = (((((5.0 * a5) * t + 4.0 * a4) * t + 3.0 * a3) * t + 2.0 * b2) * t + d0) * inv_h
        out[k, 2] = ((((20.0 * a5) * t + 12.0 * a4) * t + 6.0 * a3) * t + 2.0 * b2) * inv_h2


@dataclass(frozen=True, eq=False)
class GridProfile(Profile):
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
    # the cell polynomials of the cells runs have needed so far, as {"cells": (c_lo, poly)}: a
    # sample's wheels cross a few thousand of the grid's cells, the same in every sample of a
    # study; shared with the copies ``dataclasses.replace`` makes (a run-in)
    _cells: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        n = self.x_grid.shape[0] if self.x_grid.ndim == 1 else -1
        if n < 2 or any(a.shape != (n,) for a in (self.r, self.dr, self.ddr)):
            raise ValueError("GridProfile: x_grid, r, dr, ddr must be 1-D arrays of equal length >= 2")
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise ValueError(f"GridProfile.period = {self.period!r}: must be a finite number > 0")

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Profile and derivatives at arbitrary positions.

        Parameters
        ----------
        x : array_like
            Longitudinal positions (m), any real value (wrapped modulo ``period``).

        Returns
        -------
        r, dr, ddr : numpy.ndarray
            ``r(x)``, ``r'(x)``, ``r''(x)`` of the quintic Hermite interpolant of ``r, r', r''``
            on the periodic grid, each with the shape of ``x``.  The three are derivatives of one
            C2 function, as the contact constraint needs: interpolating them separately (linearly)
            gives an ``r`` with kinks at the grid points, which a wheel in rigid contact feels as
            impulses that grow as the time step shrinks.
        """
        out = self.table(x)
        return out[..., 0], out[..., 1], out[..., 2]

    def table(self, x: np.ndarray) -> np.ndarray:
        flat = np.ascontiguousarray(x, dtype=float).reshape(-1)
        out = np.empty(np.shape(x) + (3,))
        m = self.r.size
        inv_h = m / self.period
        lo, hi = (float(flat.min()), float(flat.max())) if flat.size else (math.inf, -math.inf)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            lo, hi = _finite_range(flat)
        c0, poly = self._cells.get("cells", (0, np.empty((0, 6))))
        # the cells of the lowest and highest position (numbered without wrapping), and one more
        # on each side: the kernel finds each position's cell in the same way
        c_lo, c_hi = (math.floor(lo * inv_h) - 1, math.floor(hi * inv_h) + 1) if lo <= hi else (0, -1)
        if c_lo <= c_hi and poly.shape[0] < m and not (c0 <= c_lo and c_hi < c0 + poly.shape[0]):
            # each position then costs one Horner evaluation, half the time of forming its
            # cell's polynomial again; the window only grows, up to one period
            if poly.shape[0]:
                c_lo, c_hi = min(c_lo, c0), max(c_hi, c0 + poly.shape[0] - 1)
            c0, poly = c_lo, _cell_polynomials(self.r, self.dr, self.ddr, self.period, c_lo, min(c_hi - c_lo + 1, m))
            readonly(poly)
            self._cells["cells"] = (c0, poly)
        if poly.shape[0]:
            _horner(flat, poly, c0, m, inv_h, out.reshape(-1, 3))
        else:                                   # no finite position
            out[:] = np.nan
        return out

    @property
    def omega_max(self) -> float:
        """Highest spatial angular frequency in the profile [rad/m] (0 for a smooth track): at
        speed v it excites the vehicle at ``v omega_max / 2 pi`` Hz."""
        return float(np.max(self.omegas)) if self.omegas.size else 0.0

    @property
    def variance(self) -> float:
        """Mean of ``r**2`` over the grid (m^2); equals ``sum(A_n**2)/2`` exactly."""
        return float(np.mean(np.square(self.r)))
