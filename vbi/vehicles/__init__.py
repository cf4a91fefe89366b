"""Vehicle models: each reduces to mass, damping and stiffness matrices, contact DOFs and axle
offsets (:class:`Vehicle`).  One module per vehicle type (``vehicle.type``), found by name
(:data:`VEHICLES`); a module defines ``KEYS`` (its configuration keys) and ``build(node)``.

Conventions (package-wide, see the README): vertical displacements are positive *downward*;
a pitch rotation ``theta`` is positive when the front goes down, so a point a distance ``s``
ahead of a body's centre moves ``u + s * theta``.  Axle offsets are distances *behind* the
first (leading) axle.  Matrices are assembled from springs and dampers (``K = sum k a a^T``
with ``a`` the elongation row of each spring), so they are symmetric by construction.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..bounds import (
    MAX_AXLE_LOAD,
    MAX_AXLES,
    MAX_VEHICLE_LENGTH,
    bounded,
    budget_of,
    inertia,
    mass,
    memory_budget,
    out_of_memory,
)
from ..contact import DEFAULT_WHEEL_RADIUS, LAWS, ContactLaw, hertz_constant
from ..registry import Registry
from ..validate import ConfigError, Node

GRAVITY = 9.81  # m/s^2, as in the thesis
#: What the bound of an axle's distance behind the leading one is, for messages.
LENGTH_NOTE = "a distance behind the leading axle in m; the longest trains run are 7.3 km long"
CONTACT_KEYS = ("contact", "hertz_constant", "wheel_radius", "contact_stiffness", "contact_damping")
VEHICLES = Registry("vehicle type", "vehicle", __name__, ("build",), common=("type", "name", *CONTACT_KEYS))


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


def axle_offsets(node: Node, k: str = "axle_offsets") -> list[float]:
    """Checked axle offsets: a non-empty, non-decreasing list starting at 0 [m]."""
    offs = node.get(k)
    if not isinstance(offs, list) or not offs:
        raise ConfigError(f"{node.key(k)} = {offs!r}: must be a non-empty list of distances >= 0 [m]")
    check_axle_count(len(offs), node.key(k))
    vals = [bounded(f"{node.key(k)}[{i}]", x, LENGTH_NOTE, ge=0, le=MAX_VEHICLE_LENGTH) for i, x in enumerate(offs)]
    if vals[0] != 0 or any(b < a for a, b in zip(vals, vals[1:])):
        raise ConfigError(f"{node.key(k)} = {offs!r}: must start at 0 and not decrease "
                          "(distances behind the leading axle)")
    return vals


def check_axle_count(n: int, key: str) -> None:
    """Refuse more than :data:`~vbi.bounds.MAX_AXLES` axles (``key`` gives them), before any
    array of that size is formed."""
    if n > MAX_AXLES:
        raise ConfigError(f"{key}: {n} axles, more than {MAX_AXLES} (the longest trains run have about 2800); "
                          "model the part of the traffic that can be on the bridge at once")


def bounded_key(node: Node, k: str) -> float:
    """A key > 0 of a vehicle node, bounded by what it is: masses (``*_mass``) by
    :data:`~vbi.bounds.MAX_MASS`, inertias (``*_inertia``) by :data:`~vbi.bounds.MAX_INERTIA`,
    lengths (``*_distance``, ``half_*``) by :data:`~vbi.bounds.MAX_VEHICLE_LENGTH`; others
    (stiffnesses) only > 0."""
    if k.endswith("_mass"):
        return mass(node.key(k), node.get(k))
    if k.endswith("_inertia"):
        return inertia(node.key(k), node.get(k))
    if k.endswith("_distance") or k.startswith("half_"):
        return bounded(node.key(k), node.get(k), "a length in m", gt=0, le=MAX_VEHICLE_LENGTH)
    return node.number(k, gt=0)


def contact_law(node: Node) -> ContactLaw:
    """The checked contact law of a vehicle node (``vehicle.contact`` and its parameters)."""
    law = node.choice("contact", LAWS, default="rigid")
    radius = node.number("wheel_radius", gt=0, le=5.0, default=DEFAULT_WHEEL_RADIUS)   # [m]: rail wheels 0.4-0.6
    c_h = node.auto_number("hertz_constant", gt=0)
    k_c = node.auto_number("contact_stiffness", gt=0, le=MAX_VEHICLE_STIFFNESS)
    return ContactLaw(law, hertz_constant(radius) if c_h is None else c_h, k_c,
                      node.number("contact_damping", ge=0, le=MAX_VEHICLE_DAMPING, default=0.0))


# [N/m] and [N s/m] per entry of K and C, rotational DOFs (N m/rad: a spring times an arm of
# metres squared) included: a wheel on a Hertz spring is about 1.5e9 N/m, a suspension 1e6-1e7
MAX_VEHICLE_STIFFNESS = 1e13
MAX_VEHICLE_DAMPING = 1e11


def check_matrix_entries(vehicle: Vehicle) -> None:
    """Refuse a vehicle whose stiffness or damping entries are beyond any vehicle's (a unit slip
    or a typo such as 1e300), which would otherwise give a meaningless time step or response."""
    for what, A, limit, unit in (("stiffness", vehicle.K, MAX_VEHICLE_STIFFNESS, "N/m"),
                                 ("damping", vehicle.C, MAX_VEHICLE_DAMPING, "N s/m")):
        big = float(np.abs(A).max()) if A.size else 0.0
        if not big <= limit:
            raise ConfigError(f"vehicle: a {what} entry of {big:.4g} {unit} (or per rad), more than {limit:g}: "
                              f"no vehicle's springs and dampers reach it; check the vehicle's {what} keys and "
                              "their units")


def check_static_loads(vehicle: Vehicle) -> None:
    """Refuse a vehicle whose static wheel loads exceed :data:`~vbi.bounds.MAX_AXLE_LOAD` (its
    masses are each within their bounds, but too much of them rests on one wheel)."""
    if vehicle.forces is not None or not vehicle.n_dofs:
        return                      # moving forces: each load is checked as it is read
    _, loads = vehicle.reference_state()
    worst = int(np.argmax(loads))
    if not loads[worst] <= MAX_AXLE_LOAD:
        raise ConfigError(f"vehicle: wheel {worst} carries a static load of {loads[worst]:.4g} N, more than "
                          f"{MAX_AXLE_LOAD:g} N (the heaviest axles in service carry about 0.4 MN); check the "
                          "masses of the vehicle (vehicle.body_mass, vehicle.mass, ... in kg)")


def build_vehicle(cfg: dict) -> Vehicle:
    """The validated vehicle of a plain run configuration (``cfg["vehicle"]``)."""
    node = Node(cfg.get("vehicle"), "vehicle")
    # a train estimates its dense matrices against the run's budget (a solver key)
    with memory_budget(budget_of(cfg)):
        try:
            vehicle = VEHICLES.select(node).build(node)
        except MemoryError:
            raise out_of_memory("building the vehicle model") from None
        except np.linalg.LinAlgError as exc:
            raise ConfigError(f"vehicle: its matrices cannot be solved ({exc}); check the stiffnesses and masses "
                              "of vehicle (in N/m and kg: a value far out of range makes them singular)") from None
    check_matrix_entries(vehicle)
    check_static_loads(vehicle)
    law = contact_law(node)
    if law.rigid:
        return vehicle
    if vehicle.n_dofs == 0:
        raise ConfigError(f"vehicle.contact = {law.law!r}: a moving force has no wheel to leave the rail; "
                          "use vehicle.contact = rigid or a vehicle with wheel DOFs")
    light = np.flatnonzero(vehicle.wheel_mass <= 0)
    if light.size:
        raise ConfigError(f"vehicle.contact = {law.law!r}: every wheel needs a mass > 0 on its contact spring "
                          f"(wheel {int(light[0])} has none)")
    return dataclasses.replace(vehicle, contact=law)
