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

from ._checks import (
    LENGTH_NOTE,
    MAX_VEHICLE_DAMPING,
    MAX_VEHICLE_STIFFNESS,
    axle_offsets,
    bounded_key,
    check_axle_count,
    check_matrix_entries,
    check_static_loads,
    contact_law,
)
from ._registry import CONTACT_KEYS, VEHICLES, build_vehicle
from ._vehicle import GRAVITY, Vehicle, assemble, default_spacings

__all__ = [
    "CONTACT_KEYS", "GRAVITY", "LENGTH_NOTE", "MAX_VEHICLE_DAMPING", "MAX_VEHICLE_STIFFNESS", "VEHICLES", "Vehicle",
    "assemble", "axle_offsets", "bounded_key", "build_vehicle", "check_axle_count", "check_matrix_entries",
    "check_static_loads", "contact_law", "default_spacings",
]
