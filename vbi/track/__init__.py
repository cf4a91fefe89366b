"""Track and road vertical profiles: one module per profile type (``track.type``), found by name
(:data:`PROFILES`); a module defines ``KEYS`` (its configuration keys) and ``build(node) -> Profile``.

Sign convention: ``r(x)`` is the deviation of the running surface, **positive downward** (a dip),
like every vertical displacement in the package; ``r'`` and ``r''`` are its derivatives with
respect to the longitudinal coordinate ``x`` [m], measured from the bridge entrance (``x < 0``
before the bridge).

Every track node also takes the common keys ``add`` (a list of profile nodes whose profiles are
added to the main one, :class:`SumProfile`) and ``run_in`` [m] (carried as
:attr:`Profile.run_in`); see ``docs/profiles.md``.
"""
from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numba import njit

from ..bounds import MAX_FEATURE_HEIGHT, out_of_memory
from ..newmark import LOOP_MATH
from ..registry import Registry
from ..validate import ConfigError, Node, check_number

#: The range of a bump's, ramp's or step's height [m] (:data:`vbi.bounds.MAX_FEATURE_HEIGHT`).
HEIGHT = {"ge": -MAX_FEATURE_HEIGHT, "le": MAX_FEATURE_HEIGHT}
#: Keys of an added profile that belong to the whole track, not to one of its parts.
TRACK_ONLY_KEYS = ("add", "run_in")
MAX_RUN_IN = 1.0e5      # [m] 100 km of approach: far more than any run needs to settle


class ProfileRegistry(Registry):
    """The registry of profile types; a node's ``add`` items are profile nodes too, each checked
    like the main node (keys named ``track.add[i].<key>``)."""

    def select(self, node: Node):
        model = super().select(node)
        for item in added_nodes(node):
            name = item.get(self.type_key)
            item.check_keys(("type", "name", *getattr(self.get(name, item.key(self.type_key)), "KEYS", ())),
                            f"{self.kind} {name}")
        return model


PROFILES = ProfileRegistry("track profile type", "track", __name__, ("build",), default="smooth",
                           common=("type", "name", *TRACK_ONLY_KEYS))


def _empty() -> np.ndarray:
    a = np.zeros(0)
    a.setflags(write=False)
    return a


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

    def check_run(self, x_min: float, x_max: float) -> None:
        """Raise :class:`~vbi.validate.ConfigError` if the profile cannot serve wheels travelling
        over ``[x_min, x_max]`` [m] (a measured file too short, a feature off the path)."""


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


def added_nodes(node: Node) -> list[Node]:
    """The profile nodes of a track node's ``add`` list, each named ``<prefix>.add[i]``.

    An added profile takes the keys of its own type only: ``add`` (no nesting) and ``run_in``
    belong to the whole track and are refused there, and its ``type`` must be given (an item
    without one would silently be the default, smooth track).
    """
    add = node.get("add", [])
    example = "{type: bump, start_x: 12.0, length: 1.0, height: 0.01}"
    if not isinstance(add, list):
        raise ConfigError(f"{node.key('add')} = {add!r}: must be a list of profile nodes, e.g. [{example}]")
    out = []
    for i, item in enumerate(add):
        key = f"{node.key('add')}[{i}]"
        if not isinstance(item, dict):
            raise ConfigError(f"{key} = {item!r}: must be a profile node (a mapping with a type, e.g. {example})")
        if "add" in item:
            raise ConfigError(f"{key}.add: an added profile cannot add profiles itself; list every profile "
                              f"in {node.key('add')}")
        if "run_in" in item:
            raise ConfigError(f"{key}.run_in: the run-in belongs to the whole track; set {node.key('run_in')}")
        if item.get("type") is None:
            raise ConfigError(f"{key}.type: missing; an added profile names its type, one of "
                              f"{', '.join(PROFILES.names())}")
        out.append(Node(item, key))
    return out


def build_profile(cfg: dict) -> Profile:
    """The validated profile of a plain run configuration (``cfg["track"]``): the main profile,
    plus those of ``track.add`` (a :class:`SumProfile`), carrying ``track.run_in``."""
    node = Node(cfg.get("track"), "track")
    try:
        main = PROFILES.select(node).build(node)          # select also checks the added nodes' keys
        added = [PROFILES.get(item.get("type"), item.key("type")).build(item) for item in added_nodes(node)]
    except MemoryError:
        raise out_of_memory("building the track profile") from None
    profile = SumProfile((main, *added)) if added else main
    run_in = check_number(node.key("run_in"), node.get("run_in", 0.0), ge=0, le=MAX_RUN_IN)
    # profiles are cached and shared: a run-in makes a copy (the arrays are shared, not copied)
    return dataclasses.replace(profile, run_in=run_in) if run_in else profile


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
