"""The checks of a vehicle node's keys (axle offsets, bounded masses, inertias and lengths, the
contact law) and of the vehicle they build (its stiffness and damping entries, its static wheel
loads)."""
from __future__ import annotations

import numpy as np

from ..bounds import MAX_AXLE_LOAD, MAX_AXLES, MAX_VEHICLE_LENGTH, bounded, inertia, mass
from ..contact import DEFAULT_WHEEL_RADIUS, LAWS, ContactLaw, hertz_constant
from ..validate import ConfigError, Node
from ._vehicle import Vehicle

#: What the bound of an axle's distance behind the leading one is, for messages.
LENGTH_NOTE = "a distance behind the leading axle in m; the longest trains run are 7.3 km long"
# [N/m] and [N s/m] per entry of K and C, rotational DOFs (N m/rad: a spring times an arm of
# metres squared) included: a wheel on a Hertz spring is about 1.5e9 N/m, a suspension 1e6-1e7
MAX_VEHICLE_STIFFNESS = 1e13
MAX_VEHICLE_DAMPING = 1e11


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
