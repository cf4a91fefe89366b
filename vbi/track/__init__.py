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

from ._grid import GridProfile
from ._profile import HEIGHT, Profile, SumProfile, check_feature, check_field, path_message, readonly
from ._registry import MAX_RUN_IN, PROFILES, TRACK_ONLY_KEYS, ProfileRegistry, added_nodes, build_profile

__all__ = [
    "HEIGHT", "MAX_RUN_IN", "PROFILES", "TRACK_ONLY_KEYS", "GridProfile", "Profile", "ProfileRegistry", "SumProfile",
    "added_nodes", "build_profile", "check_feature", "check_field", "path_message", "readonly",
]
