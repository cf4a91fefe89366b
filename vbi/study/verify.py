"""Verification of a study store against its integrity records (:mod:`vbi.study.integrity`),
and the verified view that readers go through.

:func:`verify_store` checks a store against its records without decoding any chunk (blosc
does not reject a truncated chunk: it decodes garbage).  A batch is trusted only if its record
is readable and every file matches it; a directory or a symbolic link where a file belongs is
damage (a link is never followed).  A damaged or unrecorded batch reads as pending: on resume
it is recomputed (:func:`vbi.study.integrity.reset_batch` removes its files first).  Readers go
through :func:`checked_store`, which serves a batch's files only with the bytes the check
accepted, so that a batch written or rewritten meanwhile (a run going on) reads as pending, not
as chunks of two states.  Damaged template files are rebuilt from the study definition, which
determines them (:func:`vbi.study.integrity.repair_template`).

A store written before these records existed has no ``.manifest`` and no ``integrity``
attribute: it is read with a warning that it cannot be verified, and is not resumed.
"""
from __future__ import annotations

import dataclasses
import json
import os
import time
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import zarr

from ..validate import ConfigError
from .integrity import (
    TEMPLATE_RECORD,
    batch_record,
    bytes_digest,
    file_digest,
    read_json,
    valid_batch_record,
    valid_template_record,
)
from .layout import DONE, FAILED, MANIFEST, PENDING, STORE, ZARR_FORMAT
from .spec import StudySpec

RESTART = ("Nothing was changed; run with study.restart=true to discard the store and start afresh, or in "
           "another run dir (hydra.run.dir=...)")


@dataclass(eq=False)
class VerifyReport:
    """What :func:`verify_store` found.

    Attributes
    ----------
    state : ``absent`` (no store), ``foreign`` (not a vbi store), ``other`` (another study),
        ``legacy`` (written without records), ``incomplete`` (no template record: creation
        interrupted) or ``checked`` (records read; see the fields below).
    template_bad : template file -> what is wrong with it.
    committed : first samples of the batches whose files all match their records.
    records : the digests of the files of each committed batch (what :class:`CheckedStore`
        serves).
    damaged : first sample of a batch -> {file: what is wrong}.
    unrecorded : first samples of batches with chunk files but no record (an interrupted
        write, or a lost record): not trusted.
    status : per-sample status counting committed batches only (the others read as pending);
        None if it could not be read.
    """

    path: Path
    state: str
    message: str = ""
    study: str | None = None
    fingerprint: str | None = None
    n_samples: int = 0
    batch_size: int = 0
    template_files: int = 0
    template_bad: dict[str, str] = field(default_factory=dict)
    template_record: dict | None = None
    committed: tuple[int, ...] = ()
    damaged: dict[int, dict[str, str]] = field(default_factory=dict)
    unrecorded: tuple[int, ...] = ()
    status: np.ndarray | None = None
    seconds: float = 0.0
    records: dict[int, dict] = field(default_factory=dict)   # committed batch -> its files' digests

    @property
    def ok(self) -> bool:
        """The template and every batch with data on disk match their records."""
        return self.state == "checked" and not self.template_bad and not self.damaged and not self.unrecorded

    @property
    def complete(self) -> bool:
        """Verified, and every sample done."""
        return self.ok and self.status is not None and bool(np.all(self.status == DONE))

    @property
    def n_batches(self) -> int:
        return -(-self.n_samples // self.batch_size) if self.batch_size else 0

    def batches(self, start: int) -> str:
        return f"samples {start}-{min(start + self.batch_size, self.n_samples) - 1}"

    def untrusted(self) -> list[int]:
        """First samples of the batches that read as pending although data of them is on disk."""
        return sorted([*self.damaged, *self.unrecorded])

    def summary(self, limit: int = 20) -> str:
        """Plain text: the verdict, then one line per damaged file or batch (at most ``limit``)."""
        if self.state != "checked":
            return self.message
        head = (f"{self.path}: verified" if self.ok else f"{self.path}: NOT verified") + (
            f" (sha256, {self.seconds:.2f} s): template {self.template_files} files"
            f"{', ' + str(len(self.template_bad)) + ' damaged' if self.template_bad else ' intact'}; "
            f"{len(self.committed)} of {self.n_batches} batches committed and intact")
        if self.status is not None:
            head += (f"; {int(np.sum(self.status == DONE))}/{self.n_samples} samples done, "
                     f"{int(np.sum(self.status == FAILED))} failed")
        lines = [f"  template file {k}: {v}" for k, v in sorted(self.template_bad.items())]
        lines += [f"  damaged batch, {self.batches(s)}: " + ", ".join(f"{k} {v}" for k, v in probs.items())
                  for s, probs in sorted(self.damaged.items())]
        if self.unrecorded:
            lines.append(f"  {len(self.unrecorded)} batches hold data but no record (interrupted write or "
                         f"lost record), not trusted: " + ", ".join(map(self.batches, self.unrecorded[:limit])))
        if len(lines) > limit:
            lines = [*lines[:limit], f"  ... and {len(lines) - limit} more"]
        if not self.ok:
            lines.append("  rerun the study (the same command) to recompute or rebuild what is listed")
        return "\n".join([head, *lines])


def store_path(path: str | Path) -> Path:
    """``study.zarr`` itself, given it or its run dir."""
    p = Path(path)
    return p / STORE if p.name != STORE and (p / STORE).exists() else p


def verify_store(path: str | Path, spec: StudySpec | None = None) -> VerifyReport:
    """Check a study store against its integrity records; nothing is changed.

    Parameters
    ----------
    path : the store (``study.zarr``) or its run dir.
    spec : the study it must hold (fingerprint and size); None: any study.

    Returns
    -------
    VerifyReport : ``ok`` if the template and every batch with data on disk match their
        records, ``complete`` if moreover every sample is done.
    """
    t0 = time.perf_counter()
    p = store_path(path)
    if not p.exists():
        return VerifyReport(p, "absent", f"{p}: no study store there")
    attrs = read_json(p / ".zattrs")
    attrs = attrs if isinstance(attrs, dict) else {}
    record = read_json(p / TEMPLATE_RECORD)
    record = record if valid_template_record(record) else None
    ours = (p / MANIFEST).is_dir() or "integrity" in attrs
    fingerprint = record["fingerprint"] if record else attrs.get("fingerprint")
    study = record["study"] if record else attrs.get("study")
    base = dict(path=p, study=study, fingerprint=fingerprint)
    if spec is not None and fingerprint is not None and fingerprint != spec.fingerprint:
        stored = record.get("inputs") if record else _json_attr(attrs, "input_files")
        return VerifyReport(state="other", message=_other_study(p, study, fingerprint, spec, stored), **base)
    if not ours:
        if fingerprint is None:
            return VerifyReport(state="foreign", message=(
                f"{p} exists but is not a readable vbi study store; move it away or choose another run dir "
                "(hydra.run.dir=...)"), **base)
        return VerifyReport(state="legacy", batch_size=int(attrs.get("batch_size") or 0),
                            n_samples=int(attrs.get("n_samples") or 0), message=(
            f"{p} was written by a vbi without integrity records (no {MANIFEST}/): its data can be read "
            "(vbi.open_study warns) but not verified, so it is neither resumed nor analysed. Move it away "
            "(or delete it) to recompute the study in this run dir"), **base)
    if record is None:
        return VerifyReport(state="incomplete", batch_size=int(attrs.get("batch_size") or 0),
                            n_samples=int(attrs.get("n_samples") or 0), message=(
            f"{p}: incomplete store: no readable {TEMPLATE_RECORD} (its creation was interrupted, or the "
            "record was lost); running the study again rebuilds the template and recomputes what cannot "
            "be verified"), **base)
    n, b = record["n_samples"], record["batch_size"]
    if spec is not None and n != spec.n_samples:
        return VerifyReport(state="other", message=f"{p}: has {n} samples, this study has {spec.n_samples}",
                            **base)
    rep = VerifyReport(state="checked", n_samples=n, batch_size=b, template_files=len(record["files"]),
                       template_record=record, **base)
    rep.template_bad = {k: prob for k, want in sorted(record["files"].items()) if (prob := _compare(p / k, want))}
    _check_batches(p, rep)
    rep.status = _committed_status(p, rep)
    rep.seconds = time.perf_counter() - t0
    return rep


def _check_batches(p: Path, rep: VerifyReport) -> None:
    """Sort every batch of a store into committed (its record read and every file matching it),
    damaged, unrecorded (data on disk but no record) or never written."""
    n, b = rep.n_samples, rep.batch_size
    patterns = rep.template_record["batch_chunks"]
    interrupted = _interrupted_writes(p, patterns, b)
    committed, unrecorded = [], []
    for start in range(0, n, b):
        stop = min(start + b, n)
        expected = {pat.format(start // b) for pat in patterns.values()}
        rp = batch_record(p, start)
        if not rp.exists():
            if start // b in interrupted or any((p / k).exists() for k in expected):
                unrecorded.append(start)
            continue
        rec = read_json(rp)
        if not valid_batch_record(rec, start, stop, expected):
            rep.damaged[start] = {f"{MANIFEST}/{start}.json": "unreadable or not this batch's record"}
            continue
        probs = {k: prob for k, want in sorted(rec["files"].items()) if (prob := _compare(p / k, want))}
        if probs:
            rep.damaged[start] = probs
        else:
            committed.append(start)
            rep.records[start] = rec["files"]
    rep.committed, rep.unrecorded = tuple(committed), tuple(unrecorded)


def _compare(path: Path, want: dict | None) -> str | None:
    """What is wrong with a file against its recorded digest (None: nothing)."""
    got = file_digest(path)
    if got is not None and "kind" in got:
        return (f"{got['kind']} where a file belongs (not trusted)" if want is not None
                else f"unexpected: {got['kind']} (the batch wrote no such chunk)")
    if want is None:
        return None if got is None else "unexpected (the batch wrote no such chunk)"
    if got is None:
        return "missing"
    if got == want:
        return None
    if got["size"] < want["size"]:
        return f"truncated ({got['size']} of {want['size']} bytes)"
    if got["size"] != want["size"]:
        return f"altered ({got['size']} bytes, {want['size']} recorded)"
    return "altered (sha256 differs)"


def _json_attr(attrs: dict, name: str):
    try:
        return json.loads(attrs[name]) if name in attrs else None
    except (TypeError, ValueError):
        return None


def _other_study(p: Path, study, fingerprint: str, spec: StudySpec, stored) -> str:
    """Why the store at ``p`` is not of ``spec``: its input files changed (named one by one) if
    everything else is the same, else a different study."""
    from .inputs import changed_inputs, valid_record

    stored = stored if valid_record(stored) else {}
    if stored or spec.inputs:
        lines = changed_inputs(stored, spec.inputs)
        if stored and lines and dataclasses.replace(spec, inputs=stored).fingerprint == fingerprint:
            return (f"{p}: its samples were computed from input files that have changed since:\n  "
                    + "\n  ".join(lines) + f"\n{RESTART}")
        if not stored and dataclasses.replace(spec, inputs={}).fingerprint == fingerprint:
            files = ", ".join(f"{k} = {r['path']}" for k, r in spec.inputs.items())
            return (f"{p} was written by a vbi that did not record the contents of input files, and this study "
                    f"reads {files}: whether they changed since cannot be told, so the store is not resumed. "
                    f"{RESTART}")
    return (f"{p} holds a different study ({study!r}, fingerprint {fingerprint}) than this one "
            f"({spec.name!r}, {spec.fingerprint}): its design, factors, outputs, base run or input files differ. "
            f"{RESTART}")


def _interrupted_writes(p: Path, patterns: dict[str, str], b: int) -> set[int]:
    """Chunk indices with temporaries of an interrupted write (zarr's ``<i>.<hex>.partial``,
    ours ``.<start>.json.<pid>-<hex>.tmp``): a kill before any chunk file of a batch was in
    place leaves only these."""
    found = set()
    for d in {pat.split("/", 1)[0] for pat in patterns.values()}:
        with os.scandir(p / d) if (p / d).is_dir() else nullcontext([]) as entries:
            found |= {int(head) for e in entries if e.name.endswith(".partial")
                      and (head := e.name.split(".", 1)[0]).isdigit()}
    if (p / MANIFEST).is_dir():
        with os.scandir(p / MANIFEST) as entries:
            found |= {int(head) // b for e in entries if e.name.endswith(".tmp")
                      and (head := e.name[1:].split(".", 1)[0]).isdigit()}
    return found


def _committed_status(p: Path, report: VerifyReport) -> np.ndarray | None:
    """Per-sample status decoded from the verified bytes only: a batch that is not committed, or
    whose status chunk changed since it was hashed (a run rewriting it), reads as pending."""
    status = np.full(report.n_samples, PENDING, dtype=np.int8)
    if not report.committed:
        return status
    try:
        arr = zarr.open_group(checked_store(p, report), mode="r", zarr_format=ZARR_FORMAT)["status"]
        return np.asarray(arr[:], dtype=np.int8)
    except Exception:  # noqa: BLE001 - damaged metadata: the caller sees it in template_bad
        return None


# ------------------------------------------------------------------------- verified reads
@dataclass(eq=False)
class ReadState:
    """What a :class:`CheckedStore` serves: ``hidden`` files read as absent; a batch file in
    ``expected`` only with its recorded sha256 (None: the batch wrote none, it reads as absent);
    ``changed`` collects the files that no longer match.  Shared by every copy of the store
    that zarr makes."""

    hidden: set[str]
    expected: dict[str, dict | None]
    keys: dict[str, int]                 # batch file -> first sample of its batch
    changed: set[str] = field(default_factory=set)
    strict: bool = False                 # once the small variables are read: a changed file raises

    def changed_batches(self) -> set[int]:
        return {self.keys[k] for k in self.changed}

    def hide(self, starts: set[int]) -> None:
        self.hidden |= {k for k, s in self.keys.items() if s in starts}


class CheckedStore(zarr.storage.WrapperStore):
    """A read-only view of a store that serves the batch files only as verified: the files of a
    batch that was not committed when the store was verified read as absent (their fill value:
    NaN, pending, empty text), and a committed batch's file only if its bytes still have the
    recorded sha256.  A batch written or rewritten after the verification (a run of the study
    going on) therefore reads as it was verified, never as chunks of two states."""

    def __init__(self, store, state: ReadState):
        super().__init__(store)
        self.state = state

    def _with_store(self, store):
        return type(self)(store, self.state)

    async def get(self, key, prototype, byte_range=None):
        st = self.state
        if key in st.hidden:
            return None
        if key not in st.expected:
            return await self._store.get(key, prototype, byte_range)
        want = st.expected[key]
        if want is None:
            return None
        buf = await self._store.get(key, prototype)
        if buf is None or bytes_digest(buf.to_bytes()) != want:
            if st.strict:
                raise ConfigError(f"{key}: changed since the store was opened and verified (a run of the study "
                                  "is writing it?); open the study again to read it")
            st.changed.add(key)
            return None
        return buf if byte_range is None else await self._store.get(key, prototype, byte_range)

    async def get_partial_values(self, prototype, key_ranges):
        return [await self.get(key, prototype, byte_range) for key, byte_range in key_ranges]

    async def exists(self, key):
        st = self.state
        if key in st.hidden or (key in st.expected and st.expected[key] is None):
            return False
        return await self._store.exists(key)

    async def _get_many(self, requests):
        for key, prototype, byte_range in requests:
            yield key, await self.get(key, prototype, byte_range)


def checked_store(path: Path, report: VerifyReport) -> CheckedStore:
    """The store as ``report`` verified it (:class:`CheckedStore`)."""
    patterns = report.template_record["batch_chunks"].values()
    hidden, expected, keys = set(), {}, {}
    for start in range(0, report.n_samples, report.batch_size):
        files = {pat.format(start // report.batch_size) for pat in patterns}
        keys.update(dict.fromkeys(files, start))
        if start in report.records:
            expected.update({k: report.records[start].get(k) for k in files})
        else:
            hidden |= files
    return CheckedStore(zarr.storage.LocalStore(str(path), read_only=True), ReadState(hidden, expected, keys))
