"""The linear vehicle model every vehicle type builds (:class:`Vehicle`), and what the types share to
build one: matrices assembled from springs (:func:`assemble`) and the default load spacing.

Conventions (package-wide, see the README): vertical displacements are positive *downward*;
a pitch rotation ``theta`` is positive when the front goes down, so a point a distance ``s``
ahead of a body's centre moves ``u + s * theta``.  Axle offsets are distances *behind* the
first (leading) axle.  Matrices are assembled from springs and dampers (``K = sum k a a^T``
with ``a`` the elongation row of each spring), so they are symmetric by construction.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..contact import ContactLaw

GRAVITY = 9.81  # m/s^2, as in the thesis


@dataclass(frozen=True)
class Vehicle:
    """A linear vehicle model.

    Attributes
    ----------
    M, C, K : (n, n) matrices in the vehicle DOFs (upper-part DOFs first, contact DOFs last)
    dof_names, dof_units : names and units ("m" or "rad") of the DOFs
    contact_dofs : indices of the DOFs in contact with the running surface, one per wheel
    axle_offsets : distance of each wheel behind the leading wheel [m]
    gravity : (n,) static external load vector (weight) [N or N m]
    body_dof : DOF whose acceleration is reported as the body acceleration (None: no body)
    primary_stiffness, primary_damping : total stiffness / damping of the suspension that connects
        the wheels to the upper part (for the dimensionless groups of thesis Table 3-1)
    forces : for a moving force model (no DOFs), the constant force of each wheel [N]
    load_spacings : the repeated distances between loads, as (symbol, distance [m]) pairs, for
        the resonance speeds ``v = f1 D / i`` of reports
    report_dofs : names of the DOFs whose histories a report shows (car body, a bogie)
    contact : the wheel–rail contact law of every wheel (``vehicle.contact``)
    body_dofs : the car-body DOF of every car of a train (empty: the vehicle is one car, whose
        body is ``body_dof``; see :attr:`bodies`)
    """

    name: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    dof_names: tuple[str, ...]
    dof_units: tuple[str, ...]
    contact_dofs: np.ndarray
    axle_offsets: np.ndarray
    gravity: np.ndarray
    body_dof: int | None
    primary_stiffness: float = 0.0
    primary_damping: float = 0.0
    forces: np.ndarray | None = field(default=None)
    load_spacings: tuple[tuple[str, float], ...] = ()
    report_dofs: tuple[str, ...] = ()
    contact: ContactLaw = ContactLaw()
    body_dofs: tuple[int, ...] = ()

    @property
    def n_dofs(self) -> int:
        return self.M.shape[0]

    @property
    def n_wheels(self) -> int:
        return self.axle_offsets.size

    @property
    def total_mass(self) -> float:
        if self.forces is not None:
            return float(np.sum(self.forces) / GRAVITY)
        return float(np.sum(self.gravity) / GRAVITY)

    @property
    def wheel_mass(self) -> np.ndarray:
        w = self.contact_dofs
        return np.diag(self.M)[w] if self.n_dofs else np.zeros(self.n_wheels)

    @property
    def bodies(self) -> tuple[int, ...]:
        """The car-body DOF of every car (one for a single vehicle, none for moving forces)."""
        if self.body_dofs:
            return self.body_dofs
        return (self.body_dof,) if self.body_dof is not None else ()

    @cached_property
    def upper_dofs(self) -> np.ndarray:
        wheels = set(np.asarray(self.contact_dofs).tolist())
        return np.array([i for i in range(self.n_dofs) if i not in wheels], dtype=np.int64)

    @cached_property
    def _static_blocks(self) -> tuple[np.ndarray, ...]:
        # the partitions of K and the weight that every static solve reads (two to four per run)
        up, w = self.upper_dofs, self.contact_dofs
        return self.K[np.ix_(up, up)], self.K[np.ix_(up, w)], self.gravity[up], self.K[w], self.gravity[w]

    def static_state(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Static equilibrium with the wheels held at heights ``r`` (rigid ground + profile).

        Returns
        -------
        u : (n,) static displacements
        lam : (n_wheels,) contact forces (positive in compression) [N]
        """
        if self.forces is not None:
            return np.zeros(0), self.forces.astype(float).copy()
        Kuu, Kuw, g_up, Kw, g_w = self._static_blocks
        u = np.zeros(self.n_dofs)
        u[self.contact_dofs] = r
        if Kuu.size:
            u[self.upper_dofs] = np.linalg.solve(Kuu, g_up - Kuw @ r)
        lam = g_w - Kw @ u
        return u, lam

    @cached_property
    def _reference_state(self) -> tuple[np.ndarray, np.ndarray]:
        return self.static_state(np.zeros(self.n_wheels))

    def reference_state(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`static_state` on smooth rigid ground (every wheel at 0), computed once per vehicle:
        the static equilibrium ``u_ref`` and the static wheel loads [N] (copies)."""
        u, lam = self._reference_state
        return u.copy(), lam.copy()


def assemble(n: int, springs: list[tuple[float, dict[int, float]]]) -> np.ndarray:
    """Sum ``k a a^T`` over springs given as (k, {dof: coefficient of the elongation})."""
    K = np.zeros((n, n))
    for k, coef in springs:
        a = np.zeros(n)
        for i, c in coef.items():
            a[i] += c
        K += k * np.outer(a, a)
    return K


def default_spacings(offsets: np.ndarray) -> tuple[tuple[str, float], ...]:
    """First-to-last axle distance as the load spacing of a vehicle with several axles."""
    return (("D", float(np.max(offsets))),) if offsets.size > 1 else ()
