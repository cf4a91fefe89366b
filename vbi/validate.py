"""Validation helpers: every check names the full configuration key and what is allowed.

Configuration keys are dotted paths from the top of a run configuration, with list elements
in brackets: ``vehicle.body_mass``, ``bridge.spans[0]``.  :class:`Node` reads one group of a
configuration (``vehicle``, ``bridge``, ...) so that a model's builder writes
``node.number("body_mass", gt=0)`` and the user reads ``vehicle.body_mass = -1.0: must be a
number > 0``.
"""
from __future__ import annotations

import difflib
import math
import re
from collections.abc import Iterable
from typing import Any

_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


class ConfigError(ValueError):
    """An invalid configuration value; the message names the key and the allowed values."""


def parse_key(key: str) -> list[str | int]:
    """``"bridge.spans[0]"`` -> ``["bridge", "spans", 0]``; raises ConfigError if malformed."""
    parts: list[str | int] = []
    pos = 0
    for m in _PART.finditer(key):
        gap = key[pos:m.start()]
        if gap not in ("", ".") or (gap == "." and not parts):
            break
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if not parts or pos != len(key) or not isinstance(parts[0], str):
        raise ConfigError(f"{key!r}: not a configuration key (dotted names, list elements as "
                          "name[i], e.g. bridge.spans[0])")
    return parts


def get(cfg: dict, key: str, default: Any = None) -> Any:
    """Value at a key of a plain configuration (``default`` if absent or null)."""
    node: Any = cfg
    for part in parse_key(key):
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                return default
        elif not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return default if node is None else node


def has(cfg: dict, key: str) -> bool:
    """Whether ``key`` exists in a plain configuration (its value may be null)."""
    node: Any = cfg
    for part in parse_key(key):
        ok = (0 <= part < len(node)) if isinstance(part, int) and isinstance(node, list) else \
            (isinstance(part, str) and isinstance(node, dict) and part in node)
        if not ok:
            return False
        node = node[part]
    return True


def put(cfg: dict, key: str, value: Any) -> None:
    """Set ``key`` in a plain configuration in place; the parent must exist (a list element
    must be inside the list), so a typo cannot create a new key."""
    parts = parse_key(key)
    node: Any = cfg
    for i, part in enumerate(parts[:-1]):
        here = ".".join(str(p) for p in parts[:i + 1])
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            raise ConfigError(f"{key}: {here} does not exist in the configuration") from None
    last = parts[-1]
    if isinstance(last, int):
        if not isinstance(node, list):
            raise ConfigError(f"{key}: the value of {key.rsplit('[', 1)[0]} is {node!r}, not a list; "
                              "give it as a list (one value per span) to set one element")
        if last >= len(node):
            raise ConfigError(f"{key}: index {last} is out of range; the list has {len(node)} elements")
    elif not isinstance(node, dict):
        raise ConfigError(f"{key}: the parent is {node!r}, not a group of keys")
    node[last] = value


def suggest(name: str, candidates: Iterable[str]) -> str:
    """``"; did you mean X?"`` for the closest candidate, or an empty string.

    A name that begins candidates is taken as the first of them cut short (``damping`` ->
    ``damping_ratio``, ``steel`` -> ``steel_composite``), before any similar-looking candidate.
    """
    candidates = list(candidates)
    prefixed = [c for c in candidates if len(name) >= 3 and c.startswith(name) and c != name]
    close = prefixed[:1] or difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)
    return f"; did you mean {close[0]}?" if close else ""


def check_keys(node: dict, allowed: Iterable[str], prefix: str, what: str = "") -> None:
    """Every key of ``node`` must be one of ``allowed``; the error names the full key, the
    closest valid key and the list of valid ones."""
    allowed = list(allowed)
    for k in node:
        if k not in allowed:
            full = f"{prefix}.{k}" if prefix else str(k)
            near = suggest(str(k), allowed)
            near = near.replace("mean ", f"mean {prefix}.") if near and prefix else near
            raise ConfigError(f"{full}: unknown key{near} (valid keys{' of ' + what if what else ''}: "
                              f"{', '.join(sorted(allowed))})")


def check_number(name: str, val: Any, *, gt: float | None = None, ge: float | None = None,
                 le: float | None = None, lt: float | None = None, integer: bool = False) -> float:
    """Check a numeric value's type and range; raise ConfigError naming ``name`` otherwise."""
    # every run checks a few dozen numbers, and a study checks them per sample: the message is
    # only formatted for a value that fails
    ok = (isinstance(val, (int, float)) and not isinstance(val, bool) and math.isfinite(val)
          and (not integer or float(val).is_integer())
          and (gt is None or val > gt) and (ge is None or val >= ge)
          and (le is None or val <= le) and (lt is None or val < lt))
    if not ok:
        bounds = ((">", gt), (">=", ge), ("<=", le), ("<", lt))
        rng = " and ".join(f"{op} {b}" for op, b in bounds if b is not None)
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"{name} = {val!r}: must be {kind}{' ' + rng if rng else ''}")
    return int(val) if integer else float(val)


class Node:
    """One group of a plain configuration, read with checks whose messages name the full key."""

    def __init__(self, data: dict | None, prefix: str):
        if data is not None and not isinstance(data, dict):
            raise ConfigError(f"{prefix} = {data!r}: must be a group of keys (a preset name or a mapping)")
        self.data = data or {}
        self.prefix = prefix

    def key(self, k: str) -> str:
        return f"{self.prefix}.{k}" if self.prefix else k

    def get(self, k: str, default: Any = None) -> Any:
        v = self.data.get(k)
        return default if v is None else v

    def check_keys(self, allowed: Iterable[str], what: str = "") -> None:
        check_keys(self.data, allowed, self.prefix, what)

    def number(self, k: str, default: Any = None, **rng) -> float:
        return check_number(self.key(k), self.get(k, default), **rng)

    def integer(self, k: str, default: Any = None, **rng) -> int:
        return check_number(self.key(k), self.get(k, default), integer=True, **rng)

    def auto_number(self, k: str, **rng) -> float | None:
        """``None`` for ``auto`` (or absent), else a checked number."""
        val = self.get(k, "auto")
        return None if val == "auto" else check_number(self.key(k), val, **rng)

    def choice(self, k: str, allowed: Iterable[str], default: Any = None) -> str:
        allowed = tuple(allowed)
        val = self.get(k, default)
        if val not in allowed:
            raise ConfigError(f"{self.key(k)} = {val!r}: must be one of {', '.join(allowed)}"
                              f"{suggest(str(val), allowed)}")
        return val

    def per_span(self, k: str, n_spans: int, **rng) -> list[float]:
        """A scalar or one value per span, each checked with :func:`check_number`."""
        val = self.get(k)
        vals = val if isinstance(val, list) else [val]
        if len(vals) not in (1, n_spans):
            raise ConfigError(f"{self.key(k)} = {val!r}: must be a scalar or a list of {n_spans} values "
                              "(one per span)")
        out = [check_number(f"{self.key(k)}[{i}]" if isinstance(val, list) else self.key(k), x, **rng)
               for i, x in enumerate(vals)]
        return out * (n_spans if len(out) == 1 else 1)
