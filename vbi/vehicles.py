"""Vehicle library: each model reduces to mass, damping and stiffness matrices, contact DOFs and
axle offsets.

Conventions (package-wide, see the README): vertical displacements are positive *downward*;
a pitch rotation ``theta`` is positive when the front goes down, so a point a distance ``s``
ahead of a body's centre moves ``u + s * theta``.  Axle offsets are distances *behind* the
first (leading) axle.  Matrices are assembled from springs and dampers (``K = sum k a a^T``
with ``a`` the elongation row of each spring), so they are symmetric by construction.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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
    def upper_dofs(self) -> np.ndarray:
        return np.setdiff1d(np.arange(self.n_dofs), self.contact_dofs)

    def static_state(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Static equilibrium with the wheels held at heights ``r`` (rigid ground + profile).

        Returns
        -------
        u : (n,) static displacements
        lam : (n_wheels,) contact forces (positive in compression) [N]
        """
        if self.forces is not None:
            return np.zeros(0), self.forces.astype(float).copy()
        up, w = self.upper_dofs, self.contact_dofs
        u = np.zeros(self.n_dofs)
        u[w] = r
        if up.size:
            u[up] = np.linalg.solve(self.K[np.ix_(up, up)], self.gravity[up] - self.K[np.ix_(up, w)] @ r)
        lam = self.gravity[w] - self.K[w] @ u
        return u, lam


def _assemble(n: int, springs: list[tuple[float, dict[int, float]]]) -> np.ndarray:
    """Sum ``k a a^T`` over springs given as (k, {dof: coefficient of the elongation})."""
    K = np.zeros((n, n))
    for k, coef in springs:
        a = np.zeros(n)
        for i, c in coef.items():
            a[i] += c
        K += k * np.outer(a, a)
    return K


def moving_force(force: float | list[float] = 56407.5, axle_offsets: list[float] | None = None) -> Vehicle:
    """Constant forces moving at constant speed (no vehicle DOFs). Default: the weight of the
    Table 4-1 vehicle, 5750 kg x 9.81 m/s^2."""
    offsets = np.atleast_1d(np.asarray(axle_offsets if axle_offsets is not None else [0.0], dtype=float))
    forces = np.broadcast_to(np.asarray(force, dtype=float), offsets.shape).copy()
    z = np.zeros((0, 0))
    return Vehicle("moving_force", z, z, z, (), (), np.zeros(0, dtype=np.int64), offsets, np.zeros(0),
                   None, forces=forces)


def sprung_mass(body_mass: float = 5750.0, wheel_mass: float = 0.01, stiffness: float = 1.595e6,
                damping: float = 0.0) -> Vehicle:
    """2-DOF quarter car (thesis Section 4.2, Table 4-1). DOFs: body bounce, wheel bounce."""
    spr = [(stiffness, {1: 1.0, 0: -1.0})]
    M = np.diag([body_mass, wheel_mass])
    K = _assemble(2, spr)
    C = _assemble(2, [(damping, spr[0][1])])
    return Vehicle("sprung_mass", M, C, K, ("body_bounce", "wheel_bounce"), ("m", "m"),
                   np.array([1]), np.array([0.0]), GRAVITY * np.diag(M), body_dof=0,
                   primary_stiffness=stiffness, primary_damping=damping)


RAIL_CAR_DOFS = ("body_bounce", "body_pitch", "bogie1_bounce", "bogie1_pitch", "bogie2_bounce",
                 "bogie2_pitch", "wheelset1", "wheelset2", "wheelset3", "wheelset4")


def rail_car_10dof(body_mass: float = 34230.0, body_inertia: float = 1.624e6, bogie_mass: float = 2760.0,
                   bogie_inertia: float = 2500.0, wheel_mass: float = 1583.0,
                   primary_stiffness: float = 807.5e3, primary_damping: float = 7.5e3,
                   secondary_stiffness: float = 182.7e3, secondary_damping: float = 16.35e3,
                   half_bogie_distance: float = 8.875, half_wheelbase: float = 1.5) -> Vehicle:
    """10-DOF rail car with two bogies (thesis Section 4.3, Table 4-2).

    ``primary_*`` act per wheelset, ``secondary_*`` per bogie (both sides lumped), as the bounce
    equations (4.4), (4.6) show.  DOFs: body bounce/pitch, bogie 1 bounce/pitch, bogie 2
    bounce/pitch, wheelsets 1-4 (wheelset 1 leads; bogie 1 is the front bogie).
    """
    lc, lt = half_bogie_distance, half_wheelbase
    sec = [{2: 1.0, 0: -1.0, 1: -lc}, {4: 1.0, 0: -1.0, 1: lc}]
    pri = [{6: 1.0, 2: -1.0, 3: -lt}, {7: 1.0, 2: -1.0, 3: lt},
           {8: 1.0, 4: -1.0, 5: -lt}, {9: 1.0, 4: -1.0, 5: lt}]
    K = _assemble(10, [(secondary_stiffness, a) for a in sec] + [(primary_stiffness, a) for a in pri])
    C = _assemble(10, [(secondary_damping, a) for a in sec] + [(primary_damping, a) for a in pri])
    M = np.diag([body_mass, body_inertia, bogie_mass, bogie_inertia, bogie_mass, bogie_inertia]
                + [wheel_mass] * 4)
    vertical = np.array([1, 0, 1, 0, 1, 0, 1, 1, 1, 1], dtype=float)
    offsets = np.array([0.0, 2 * lt, 2 * lc, 2 * lc + 2 * lt])
    units = tuple("rad" if "pitch" in n else "m" for n in RAIL_CAR_DOFS)
    return Vehicle("rail_car_10dof", M, C, K, RAIL_CAR_DOFS, units, np.arange(6, 10), offsets,
                   GRAVITY * M @ vertical, body_dof=0, primary_stiffness=4 * primary_stiffness,
                   primary_damping=4 * primary_damping)


def generic(mass: list[list[float]], damping: list[list[float]], stiffness: list[list[float]],
            contact_dofs: list[int], axle_offsets: list[float], rotational_dofs: list[int] | None = None,
            body_dof: int | None = 0, dof_names: list[str] | None = None) -> Vehicle:
    """A vehicle defined by its own matrices.

    The weight is ``g M iota`` with ``iota`` = 1 on translational DOFs, 0 on ``rotational_dofs``.
    DOFs are reordered so that contact DOFs come last (the order the solvers partition by).
    """
    M, C, K = (np.asarray(a, dtype=float) for a in (mass, damping, stiffness))
    n = M.shape[0]
    contact = [int(i) for i in contact_dofs]
    rot = set(int(i) for i in (rotational_dofs or []))
    order = [i for i in range(n) if i not in contact] + contact
    names = list(dof_names) if dof_names else [f"dof{i}" for i in range(n)]
    P = np.ix_(order, order)
    iota = np.array([0.0 if i in rot else 1.0 for i in order])
    Mo, Co, Ko = M[P], C[P], K[P]
    n_up = n - len(contact)
    w = np.arange(n_up, n)
    kp = float(-np.sum(Ko[:n_up][:, w])) if n_up else float(np.trace(Ko[np.ix_(w, w)]))
    cp = float(-np.sum(Co[:n_up][:, w])) if n_up else float(np.trace(Co[np.ix_(w, w)]))
    return Vehicle("generic", Mo, Co, Ko, tuple(names[i] for i in order),
                   tuple("rad" if i in rot else "m" for i in order), w,
                   np.asarray(axle_offsets, dtype=float), GRAVITY * Mo @ iota,
                   body_dof=(order.index(body_dof) if body_dof is not None else None),
                   primary_stiffness=kp, primary_damping=cp)
