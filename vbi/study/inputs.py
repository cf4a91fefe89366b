"""The input files of a study: every file its runs read, with the sha256 of its contents.

A study's fingerprint (:attr:`vbi.study.spec.StudySpec.fingerprint`) covers its configuration,
and a configuration names files by path: a measured profile (``track.file``, and ``file`` of an
added profile), the matrices and deck table of an imported bridge (``bridge.mass_matrix``,
``bridge.stiffness_matrix``, ``bridge.damping_matrix``, ``bridge.deck``) and the axle table of
``vehicle=axle_loads`` (``vehicle.file``, also of a car of a train).  An edited file keeps its
path, so its contents are part of the identity too: :func:`input_files` finds the files the base
run and every discrete factor level (a preset or a path) reads and records their sha256.  The
store keeps that record (its template record and its ``input_files`` attribute), so that a store
computed from other contents is named file by file (:func:`changed_inputs`) and never resumed.

A study that reads no file has an empty record, and its identity, fingerprint and store are
those it had before input files were recorded.
"""
from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterator
from typing import Any

from ..tables import data_file
from ..validate import ConfigError

# keys that name an input file wherever they appear in a run configuration (a value that is no
# existing file is not one: the model's own validation reports a missing file it reads)
FILE_KEYS = ("file", "mass_matrix", "stiffness_matrix", "damping_matrix", "deck")


def file_keys(cfg: Any, prefix: str = "") -> Iterator[tuple[str, str]]:
    """``(dotted key, configured value)`` of every key of a run configuration that names a file.

    Cars of a train given as a preset (``cars: [axle_loads]`` or ``{preset: axle_loads, ...}``)
    are looked up in the preset, with the item's own keys over it, as the train builds them.
    """
    if isinstance(cfg, dict):
        for k, v in cfg.items():
            key = f"{prefix}.{k}" if prefix else str(k)
            if k in FILE_KEYS and isinstance(v, str) and v:
                yield key, v
            elif k in ("cars", "car") and prefix.endswith("vehicle"):
                items = v if isinstance(v, list) else [v]
                for i, item in enumerate(items):
                    at = f"{key}[{i}]" if isinstance(v, list) else key
                    yield from file_keys(_car(item), at)
            else:
                yield from file_keys(v, key)
    elif isinstance(cfg, list):
        for i, item in enumerate(cfg):
            yield from file_keys(item, f"{prefix}[{i}]")


def _car(item: Any) -> Any:
    """A train's car item with the keys of its preset (as :mod:`vbi.vehicles.train` merges them)."""
    name = item if isinstance(item, str) else item.get("preset") if isinstance(item, dict) else None
    if not isinstance(name, str):
        return item
    from ..config import preset

    try:
        content = preset("vehicle", name)
    except ConfigError:            # the train's validation names the unknown preset
        return item
    return {**content, **(item if isinstance(item, dict) else {})}


def file_record(file: str, key: str) -> dict | None:
    """``{"file", "path", "sha256", "size"}`` of the file a key names, None if there is none."""
    try:
        path = data_file(file, key)
    except ConfigError:
        return None
    with open(path, "rb") as fh:           # streamed: an imported model's matrices can be large
        sha = hashlib.file_digest(fh, "sha256").hexdigest()
        size = os.fstat(fh.fileno()).st_size
    return {"file": file, "path": str(path), "sha256": sha, "size": size}


def input_files(base: dict, factors: tuple | list = (), presets: dict | None = None) -> dict[str, dict]:
    """The input files of a study, by label: the dotted key for the base run's files
    (``track.file``), and ``<key> at study.factors.<name> = <level>`` for a file that only a
    factor level reads (a preset or a path of a discrete factor).

    Parameters
    ----------
    base : the resolved base run configuration.
    factors : the study's factors (:class:`vbi.study.design.Factor`); numeric levels name no file.
    presets : resolved preset contents by ``"group=name"`` (as :attr:`StudySpec.presets`).
    """
    from .spec import apply_values  # spec imports this module

    out: dict[str, dict] = {}
    seen: dict[str, str] = {}
    for key, file in file_keys(base):
        rec = file_record(file, key)
        if rec is not None:
            out[key] = rec
            seen[key] = file
    for f in factors:
        if not f.discrete or f.group is not None:
            continue
        for level in f.levels:
            if not _may_name_file(level):
                continue
            cfg = apply_values(base, {f: level}, presets)
            for key, file in file_keys(cfg):
                if seen.get(key) == file:
                    continue
                rec = file_record(file, key)
                if rec is not None:
                    out[f"{key} at study.factors.{f.name} = {_text(level)}"] = rec
    return out


def _may_name_file(level: Any) -> bool:
    if isinstance(level, tuple):
        return any(map(_may_name_file, level))
    return isinstance(level, str)


def _text(level: Any) -> str:
    return level if isinstance(level, str) else json.dumps(level)


def valid_record(inputs: Any) -> bool:
    """Whether ``inputs`` is a record of input files as :func:`input_files` makes them."""
    return isinstance(inputs, dict) and all(
        isinstance(r, dict) and isinstance(r.get("sha256"), str) and isinstance(r.get("path"), str)
        for r in inputs.values())


def changed_inputs(stored: dict[str, dict], current: dict[str, dict]) -> list[str]:
    """One line per input file whose contents differ from the store's record (or that one of
    them has and the other has not)."""
    lines = []
    for label in sorted({*stored, *current}):
        old, new = stored.get(label), current.get(label)
        if old is None:
            lines.append(f"{label} = {new['path']} is read now but was not when this store was written")
        elif new is None:
            lines.append(f"{label} = {old['path']} was read when this store was written, and is not now")
        elif old["sha256"] != new["sha256"]:
            lines.append(f"{label} = {new['path']} changed since this store was written (sha256 "
                         f"{old['sha256'][:12]}..., {old.get('size')} bytes then; {new['sha256'][:12]}..., "
                         f"{new['size']} bytes now)")
    return lines
