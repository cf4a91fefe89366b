"""Labels of collected runs: one value per task override key and run, from each run's recorded
configuration (its result's ``config`` attribute), with the run's ``.hydra/overrides.yaml`` as the
claim it is checked against.

A later run in the same job directory, even one that fails, rewrites ``.hydra/`` but leaves the
result of the earlier run in place: where the two disagree the recorded configuration wins, and a
note says so.
"""
from __future__ import annotations

import functools
import json
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from .rundata import RESULT_NAME

_MISSING = object()   # a label that neither the overrides nor the recorded config give
_DELETED = "<deleted>"


class Job(Protocol):
    """What labelling needs of a collected job (``vbi.collect`` reads it from the job directory)."""

    job_dir: Path
    overrides: list[str] | None     # None: no readable .hydra/overrides.yaml
    config: dict                    # the result's recorded configuration


@dataclass(frozen=True)
class _Claim:
    """One task override of ``.hydra/overrides.yaml``, parsed."""

    override: str      # as written
    key: str
    value: Any         # Python value (numbers as float); _DELETED for ``~key``
    text: str          # the value as written
    package: bool      # ``group@package=...``: its place in the config is not the key


@dataclass
class Labels:
    """The labels of the collected runs, in their order."""

    values: dict[str, np.ndarray]   # override key -> one label per run
    overrides: list[str]            # per run
    notes: list[str]                # per run; "" where .hydra/ agrees with the result


def label_runs(runs: Sequence[Job]) -> Labels:
    """One label per run and override key, from each run's recorded config where it holds the
    key (the overrides where it does not, e.g. a result written by another program)."""
    claims = [{c.key: c for c in map(_parse_override, r.overrides or [])} for r in runs]
    keys = ordered_union(claims)
    # keys set on their own inside a group (solver.dt next to solver=embs) are not the preset's
    inside: dict[str, set[str]] = {}
    for key in keys:
        head, _, rest = key.partition(".")
        if rest:
            inside.setdefault(head, set()).add(re.split(r"[.\[]", rest)[0])
    values: dict[str, list] = {k: [] for k in keys}
    overrides, notes = [], []
    for run, claimed in zip(runs, claims):
        wrong, rebuilt = [], []
        for key in keys:
            claim = claimed.get(key)
            truth = _recorded(run.config, key, claim, inside.get(key, set()))
            if truth is _MISSING:
                values[key].append(_MISSING if claim is None else _claim_label(claim))
                continue
            if claim is not None and _same(claim.value, truth):
                values[key].append(_claim_label(claim))
                continue
            values[key].append(truth if _is_number(truth) else _format(truth))
            setting = f"~{key}" if truth is _DELETED else f"{key}={_format(truth)}"
            rebuilt.append((key, setting))
            if claim is not None:
                wrong.append(f"{claim.override} in .hydra/overrides.yaml, {setting} in {RESULT_NAME}")
        if run.overrides is None:
            text = " ".join(setting for _, setting in rebuilt)
            why = "unreadable" if (run.job_dir / ".hydra" / "overrides.yaml").is_file() else "no"
            note = f"{why} .hydra/overrides.yaml, labelled {text}" if rebuilt else ""
        else:
            fixed = dict(rebuilt) if wrong else {}
            text = " ".join(fixed.get(c.key, c.override) for c in map(_parse_override, run.overrides))
            note = "; ".join(wrong)
        overrides.append(text)
        notes.append(note)
    return Labels({k: _label_array(v) for k, v in values.items()}, overrides, notes)


def ordered_union(keys_per_run: Iterable[Iterable[str]]) -> list[str]:
    """The keys of every run, each once, in the order they first appear."""
    seen: dict[str, None] = {}
    for keys in keys_per_run:
        seen.update(dict.fromkeys(keys))
    return list(seen)


def _claim_label(claim: _Claim) -> float | str:
    return claim.value if _is_number(claim.value) else claim.text


def _label_array(values: list) -> np.ndarray:
    if all(_is_number(v) or v is _MISSING for v in values):
        return np.array([np.nan if v is _MISSING else v for v in values], dtype=float)
    # one non-numeric value (e.g. modes=auto next to modes=5) makes the whole key text
    return np.array(["" if v is _MISSING else _text(v) for v in values])


def _recorded(cfg: dict, key: str, claim: _Claim | None, inside: set[str]) -> Any:
    """The value of an override key in a run's recorded config: a number, text, list ... or,
    for a preset group (``solver=embs``), the preset the recorded group is; _MISSING where the
    config cannot tell (key absent, a package override, a preset vbi does not ship)."""
    if claim is not None and claim.package:
        return _MISSING
    node: Any = cfg
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", key):
        if part.startswith("["):
            i = int(part[1:-1])
            found = isinstance(node, list) and i < len(node)
            node = node[i] if found else None
        else:
            found = isinstance(node, dict) and part in node
            node = node[part] if found else None
        if not found:
            return _DELETED if claim is not None and claim.value is _DELETED else _MISSING
    if isinstance(node, dict):
        chosen = claim.value if claim is not None and isinstance(claim.value, str) else None
        return _preset_of(key, node, chosen, inside) if "." not in key else _MISSING
    return node


def _preset_of(group: str, recorded: dict, chosen: str | None, inside: set[str]) -> Any:
    """The shipped preset of ``group`` that ``recorded`` is (keys in ``inside``, set on their
    own, aside); the chosen one first.  "?" when the chosen preset is not it and no other is."""
    from .config import preset
    from .validate import ConfigError

    names = _shipped_presets().get(group)
    if not names or (chosen is not None and chosen not in names):
        return _MISSING
    for name in ([chosen] if chosen else []) + [n for n in names if n != chosen]:
        try:
            content = preset(group, name)
        except ConfigError:
            continue
        if all(k in content and k in recorded and _same(content[k], recorded[k])
               for k in (set(content) | set(recorded)) - inside):
            return name
    return "?" if chosen else _MISSING


@functools.lru_cache(maxsize=1)
def _shipped_presets() -> dict[str, list[str]]:
    from .config import available_presets

    return available_presets()


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _same(a: Any, b: Any) -> bool:
    if _is_number(a) and _is_number(b):
        return math.isclose(a, b, rel_tol=1e-12) or (math.isnan(a) and math.isnan(b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def _format(value: Any) -> str:
    """A config value as an override writes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if _is_number(value):
        return f"{value:g}" if float(f"{value:g}") == value else repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(map(_format, value)) + "]"
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)


@functools.lru_cache(maxsize=1)
def _override_parser() -> Any:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create()


@functools.lru_cache(maxsize=4096)   # a sweep repeats its fixed overrides in every job
def _parse_override(override: str) -> _Claim:
    """``"speed_kmh=100"`` -> key ``speed_kmh``, value 100.0; non-numeric values stay as written."""
    text = override.split("=", 1)[1] if "=" in override else ""
    try:
        ov = _override_parser().parse_override(override)
    except Exception:   # not Hydra syntax (hand-edited file): fall back to the plain split
        key = override.split("=", 1)[0].lstrip("+~")
        try:
            return _Claim(override, key, float(text), text, False)
        except ValueError:
            return _Claim(override, key, text, text, False)
    value = ov.value()
    if ov.is_delete():
        return _Claim(override, ov.key_or_group, _DELETED, _DELETED, False)
    if _is_number(value):
        value = float(value)
    return _Claim(override, ov.key_or_group, value, value if isinstance(value, str) else text,
                  ov.package is not None)


def _text(value: float | str) -> str:
    return f"{value:g}" if isinstance(value, float) else value
