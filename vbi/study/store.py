"""The study store: one zarr dataset, created as a template and filled batch by batch, with
sha256 records that make every file of it verifiable.

Layout (dims ``sample`` and, for kept histories, ``time``, the vehicle's ``wheel``/``dof`` and
the bridge's ``track``/``edge``):
every factor as a ``(sample,)`` variable in its units, the raw design matrix, every output,
``status`` (0 pending, 1 done, -1 failed) and ``error``.  With ``study.realizations`` R > 1 each
output is ``(sample, realization)`` and has a companion ``<output>_stats`` on
``(sample, statistic)`` (:mod:`vbi.study.realizations`), both written by the sample's batch.
The ``sample`` chunk is the batch of one Dask task, so tasks never share a chunk.  Missing
chunks read as the fill value (NaN / pending / empty text), so the template costs only
metadata, and zarr writes no file for a chunk that holds only the fill value (an ``error``
chunk without failures).

Integrity records (``study.zarr/.manifest/``, JSON, sorted keys, no time stamps: two runs of a
study give byte-identical stores):

``template.json``
    size and sha256 of every file of the template (group and array metadata, the factor,
    design-matrix and coordinate chunks), the batch size, and the chunk file name of each
    batch variable.  :func:`create` writes it last, so a store without it is a template whose
    creation was interrupted; no batch can have run before it exists.
``<start>.json``, one per batch (``start`` its first sample)
    size and sha256 of every chunk file the batch wrote (each output and history, ``error``,
    ``status``), ``null`` for a chunk zarr did not write.  :func:`write_region` deletes the
    batch's record, writes the outputs, ``error``, then ``status``, and writes the record last
    (temporary file + ``os.replace``): the record is the batch's commit.

Files rather than a checksum variable: a variable's chunk would itself need a checksum, and
would show in every view of the dataset; a record is outside the dataset, written in one
atomic rename by the batch's writer alone, and readable without zarr.  The directory name
starts with a dot, so it cannot clash with a factor or output name, and zarr readers skip it
(zarr-python 3 warns about it only when a store is opened without its consolidated metadata).
The template is rendered in memory (:func:`render_template`) and written file by file, so that
creating and repairing a store write the same bytes.

:func:`verify_store` checks a store against its records without decoding any chunk (blosc
does not reject a truncated chunk: it decodes garbage).  A batch is trusted only if its record
is readable and every file matches it; a directory or a symbolic link where a file belongs is
damage (a link is never followed).  A damaged or unrecorded batch reads as pending: on resume
it is recomputed (:func:`reset_batch` removes its files first).  Readers go through
:func:`checked_store`, which serves a batch's files only with the bytes the check accepted, so
that a batch written or rewritten meanwhile (a run going on) reads as pending, not as chunks of
two states.  Damaged template files are rebuilt from the study definition, which determines
them (:func:`repair_template`).

A store written before these records existed has no ``.manifest`` and no ``integrity``
attribute: it is read with a warning that it cannot be verified, and is not resumed.
"""
from __future__ import annotations

import asyncio
import dataclasses
import errno
import hashlib
import json
import os
import secrets
import shutil
import stat
import subprocess
import time
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
import zarr
from zarr.core.sync import sync as zarr_sync

from .. import __version__
from ..results import N_ORDERS, SIGN_CONVENTION
from ..rundir import TEMPORARY
from ..validate import ConfigError, get
from .design import factor_values
from .realizations import QUANTILE_METHOD, STATISTICS, STD_DDOF, stats_name
from .spec import ERROR_CHARS, StudySpec, key_units, output_meta

STORE = "study.zarr"
PENDING, DONE, FAILED = 0, 1, -1
ZARR_FORMAT = 2   # widest reader support (zarr-python 2 and 3, other languages)
MANIFEST = ".manifest"
TEMPLATE_RECORD = f"{MANIFEST}/template.json"
RECORD_FORMAT = 1
INTEGRITY = ("size and sha256 of every file in .manifest/: template.json (the template), "
             "<first sample>.json (each batch, written last)")
# Test hook: "template" makes create() stop halfway through writing the template files, as a
# kill would; the test suite sets it, nothing else should.
FAULT_ENV = "VBI_TEST_FAULT"


def git_commit() -> str:
    """The package's git commit, or ``unknown`` outside a checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def factor_columns(spec: StudySpec, X: np.ndarray) -> dict[str, np.ndarray]:
    """The values every sample uses, per factor (relative factors multiplied by the base value)."""
    return {f.name: factor_values(f, X[:, j], get(spec.base, f.key) if f.relative else None)
            for j, f in enumerate(spec.factors)}


def history_coords(spec: StudySpec) -> dict[str, tuple]:
    """Coordinates of the extra history dims: wheel, car, dof and order from the base run's vehicle
    and solver, track and edge from its bridge."""
    if not spec.histories or spec.model != "vbi":
        return {}
    from ..bridge import build_bridge
    from ..results import across_deck_coords
    from ..vehicles import build_vehicle

    veh = build_vehicle(spec.base)
    deck = {k: (v.dims[0], v.values, v.attrs) for k, v in across_deck_coords(build_bridge(spec.base)).items()}
    return {**deck,
            "wheel": ("wheel", np.arange(veh.n_wheels), {"units": "1", "long_name": "wheel (axle) index, 0 = leading"}),
            "car": ("car", np.arange(len(veh.bodies)), {"units": "1", "long_name": "car index, 0 = leading"}),
            "dof": ("dof", np.array(veh.dof_names, dtype=str),
                    {"units": "1", "long_name": "vehicle degree of freedom"}),
            "dof_units": ("dof", np.array(veh.dof_units, dtype=str), {"units": "1", "long_name": "unit of each DOF"}),
            "order": ("order", np.arange(N_ORDERS), {"units": "1", "long_name": "order k of the asymptotic expansion"})}


def batch_variables(spec: StudySpec, n_time: int = 0) -> dict[str, tuple[tuple[str, ...], tuple[int, ...], dict]]:
    """The variables a batch writes, in store order: name -> (dims after ``sample``, shape per
    sample, attrs).  With realizations, each output has a ``realization`` dim and a companion
    ``<output>_stats`` on ``statistic``; histories are of realization 0 only."""
    sizes = {k: len(v[1]) for k, v in history_coords(spec).items()}
    sizes.update(time=n_time, realization=spec.realizations, statistic=len(STATISTICS))
    out = {}
    for name in (*spec.outputs, *spec.histories):
        dims, units, long_name = output_meta(spec, name)
        attrs = {"units": units, "long_name": long_name}
        if spec.realizations > 1:
            if name in spec.histories:
                attrs["comment"] = "realization 0 only (the track seeds as given)"
            else:
                dims = ("realization", *dims)
        out[name] = (tuple(dims), tuple(sizes[d] for d in dims), attrs)
        if spec.realizations > 1 and name in spec.outputs:
            out[stats_name(name)] = (("statistic", *dims[1:]), (len(STATISTICS), *out[name][1][1:]), {
                "units": units, "long_name": f"{long_name}: statistics over the {spec.realizations} track "
                                             "realizations of each sample",
                "quantile": spec.quantile, "std_ddof": STD_DDOF})
    for f in spec.factors:
        if f.group is not None:       # the mapping of a dimensionless factor: its key's solved values
            out[mapped_name(f)] = ((), (), {"units": key_units(f.key), "long_name": f"{f.key} solved so that "
                                            f"{f.group} = {f.name} (the other keys held)", "config_key": f.key,
                                            "group": f.group})
    return out


def mapped_name(f) -> str:
    """The stored name of the key values that realise a dimensionless factor."""
    return f"{f.name}_key_value"


def template(spec: StudySpec, X: np.ndarray, time: np.ndarray | None) -> xr.Dataset:
    """The full study dataset with lazy (never computed) output arrays."""
    import dask.array as da  # here, not in the workers: it is a fifth of their start

    n, b = X.shape[0], spec.batch_size
    cols = factor_columns(spec, X)
    data = {}
    for f in spec.factors:
        attrs = {"units": f.units, "long_name": spec.long_names.get(f.name, f.key), "config_key": f.key,
                 "kind": "discrete" if f.discrete else ("relative" if f.relative else "continuous")}
        if f.group is not None:
            attrs.update(group=f.group, realised_by=f"{f.key}, solved per sample with every other key held "
                         f"(stored as {mapped_name(f)})")
        if f.discrete:
            attrs["levels"] = json.dumps(list(f.levels))
        else:
            attrs["range"] = [f.low, f.high]
        data[f.name] = xr.Variable("sample", cols[f.name], attrs)
    data["design_matrix"] = xr.Variable(("sample", "parameter"), X, {
        "units": "1", "long_name": "design matrix in design space (level index on [0, n) for discrete factors; "
                                   "multiplier for relative factors)"})
    hcoords = history_coords(spec)
    for name, (dims, shape, attrs) in batch_variables(spec, 0 if time is None else time.size).items():
        arr = da.full((n, *shape), np.nan, chunks=(b, *shape), dtype=float)
        data[name] = xr.Variable(("sample", *dims), arr, attrs)
    data["status"] = xr.Variable("sample", da.zeros(n, chunks=b, dtype=np.int8), {
        "units": "1", "long_name": "sample status", "flag_values": [FAILED, PENDING, DONE],
        "flag_meanings": "failed pending done"})
    data["error"] = xr.Variable("sample", da.full(n, "", chunks=b, dtype=f"<U{ERROR_CHARS}"), {
        "units": "1", "long_name": "error message of a failed sample"})
    coords = {"sample": ("sample", np.arange(n), {"units": "1", "long_name": "sample index"}),
              "parameter": ("parameter", [f.name for f in spec.factors], {"units": "1", "long_name": "factor"})}
    needed = {d for name in spec.histories for d in output_meta(spec, name)[0]}
    coords.update({k: v for k, v in hcoords.items() if v[0] in needed})
    if time is not None:
        coords["time"] = ("time", time, {"units": "s", "long_name": "time (first axle at the bridge entrance at 0)"})
    if spec.realizations > 1:
        coords["realization"] = ("realization", np.arange(spec.realizations), {
            "units": "1", "long_name": "track irregularity realization (every track seed + realization)"})
        coords["statistic"] = ("statistic", np.array(STATISTICS, dtype=str), {
            "units": "1", "long_name": "statistic over the realizations of a sample", "quantile": spec.quantile,
            "std_ddof": STD_DDOF, "quantile_method": QUANTILE_METHOD})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": f"vbi study {spec.name}",
        "description": spec.description,
        "study": spec.name,
        "design": spec.design,
        "n": spec.n,
        "seed": spec.seed,
        "second_order": int(spec.second_order),
        "n_samples": n,
        "batch_size": b,
        "model": spec.model,
        "fingerprint": spec.fingerprint,
        "study_config": json.dumps(spec.identity(), default=str),
        "config": json.dumps(spec.base),
        "sign_convention": SIGN_CONVENTION,
        "vbi_version": __version__,
        "git_commit": git_commit(),
        "notes": spec.notes,
        "history_note": "histories are linearly interpolated on a common time grid; NaN after a run ends",
        "integrity": INTEGRITY,
    })
    if spec.inputs:              # absent otherwise: a study without input files keeps its bytes
        ds.attrs["input_files"] = json.dumps(spec.inputs, sort_keys=True)
    if spec.realizations > 1:     # absent otherwise: a study without realizations keeps its bytes
        ds.attrs.update({"realizations": spec.realizations, "statistic": spec.statistic, "quantile": spec.quantile,
                         "realization_note": "realization r sets every track seed to seed + r (realization 0: the "
                                             "seeds as given); histories are of realization 0"})
    return ds


def encoding(ds: xr.Dataset, batch: int) -> dict:
    enc = {}
    for name, var in ds.data_vars.items():
        chunks = tuple(batch if d == "sample" else s for d, s in zip(var.dims, var.shape))
        enc[name] = {"chunks": chunks}
    return enc


# ------------------------------------------------------------------------------ files
def unique_tmp(path: Path) -> Path:
    """A hidden temporary name next to ``path``, unique per process and call, so concurrent
    writers of the same file never share one."""
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


def replace_atomically(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a unique temporary file: a reader sees the old or the
    new content, never part of it."""
    tmp = unique_tmp(path)
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def file_digest(path: Path) -> dict | None:
    """``{"size", "sha256"}`` of a regular file, None if there is none, and ``{"kind": ...}``
    for anything else there: a directory, a symbolic link (never followed: what it points to
    is outside the records), another kind of file, or a file that cannot be read."""
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return None
    if not stat.S_ISREG(mode):
        return {"kind": _kind(mode)}
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:       # replaced by a link since the lstat (ELOOP), or unreadable
        return {"kind": "a symbolic link" if exc.errno == errno.ELOOP else f"unreadable ({exc.strerror})"}
    with os.fdopen(fd, "rb") as fh:
        try:
            sha = hashlib.file_digest(fh, "sha256").hexdigest()
        except OSError as exc:
            return {"kind": f"unreadable ({exc.strerror})"}
        return {"sha256": sha, "size": os.fstat(fh.fileno()).st_size}


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    return "not a regular file"


def remove_path(path: Path) -> None:
    """Remove whatever is at ``path``: a file, a symbolic link (not what it points to) or a
    directory tree (a chunk replaced by a directory); nothing if there is nothing."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def _bytes_digest(data: bytes) -> dict:
    return {"sha256": hashlib.sha256(data).hexdigest(), "size": len(data)}


def _dumps(record: dict) -> bytes:
    return (json.dumps(record, sort_keys=True, indent=1) + "\n").encode()


def _read_json(path: Path):
    try:
        return json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None


def _chunk_pattern(name: str, ndim: int, separator: str) -> str:
    """File name of a batch's chunk of ``name``, ``{}`` standing for the chunk index (zarr 2
    names chunk (i, 0, 0) ``i.0.0``)."""
    return f"{name}/" + separator.join(["{}"] + ["0"] * (ndim - 1))


def _is_metadata(key: str) -> bool:
    return key.rsplit("/", 1)[-1].startswith(".z")


# --------------------------------------------------------------------------- template
def render_template(ds: xr.Dataset, batch: int) -> dict[str, bytes]:
    """Every file of the store's template, with its record (``.manifest/template.json``),
    rendered in memory: creating and repairing a store write the same bytes."""
    import dask.array as da

    mem: dict = {}
    ds.to_zarr(mem, mode="w-", compute=False, consolidated=True, zarr_format=ZARR_FORMAT,
               encoding=encoding(ds, batch))
    files = {k: v.to_bytes() if hasattr(v, "to_bytes") else bytes(v) for k, v in mem.items()}
    lazy = [name for name, var in ds.data_vars.items() if isinstance(var.data, da.Array)]
    chunks = {name: _chunk_pattern(name, ds[name].ndim,
                                   json.loads(files[f"{name}/.zarray"]).get("dimension_separator", "."))
              for name in lazy}
    record = {"format": RECORD_FORMAT, "study": ds.attrs["study"], "fingerprint": ds.attrs["fingerprint"],
              "n_samples": int(ds.sizes["sample"]), "batch_size": int(batch), "batch_chunks": chunks,
              "files": {k: _bytes_digest(v) for k, v in files.items()}}
    if "input_files" in ds.attrs:    # only then: the records of studies without input files keep their bytes
        record["inputs"] = json.loads(ds.attrs["input_files"])
    files[TEMPLATE_RECORD] = _dumps(record)
    return files


def create(path: Path, ds: xr.Dataset, batch: int) -> None:
    """Write the template: metadata, the known variables (factors, design, coordinates), and
    last its record."""
    files = render_template(ds, batch)
    path.mkdir()
    (path / MANIFEST).mkdir()    # marks the directory as a vbi store from the first write on
    # data before metadata: an interrupted template is not even a readable zarr group
    keys = sorted((k for k in files if k != TEMPLATE_RECORD), key=lambda k: (_is_metadata(k), k))
    for j, key in enumerate(keys):
        if j == len(keys) // 2 and os.environ.get(FAULT_ENV) == "template":
            raise RuntimeError(f"{FAULT_ENV}=template: creation of {path} stopped after {j} of {len(keys)} files")
        target = path / key
        target.parent.mkdir(exist_ok=True)
        target.write_bytes(files[key])
    replace_atomically(path / TEMPLATE_RECORD, files[TEMPLATE_RECORD])


def repair_template(path: Path, ds: xr.Dataset, batch: int, report: VerifyReport) -> list[str]:
    """Rewrite the template files that fail verification (all of them if the template record
    is missing) from the study definition; return the files rewritten.

    The record is removed first and written last: an interrupted repair leaves a store that
    reads as incomplete, and the next run repairs it again.
    """
    files = render_template(ds, batch)
    fresh = json.loads(files[TEMPLATE_RECORD])
    if report.template_record is None:
        targets, record = [k for k in files if k != TEMPLATE_RECORD], fresh
    else:
        targets, record = list(report.template_bad), report.template_record
        lost = [k for k in targets if k not in files]
        if lost:
            raise ConfigError(f"{path}: template files {lost} are not part of this study's template "
                              "(written by another vbi version?): move the store away to recompute it")
        record["files"].update({k: fresh["files"][k] for k in targets})
    (path / MANIFEST).mkdir(parents=True, exist_ok=True)
    (path / TEMPLATE_RECORD).unlink(missing_ok=True)
    rewritten = []
    for key in sorted(targets, key=lambda k: (_is_metadata(k), k)):
        target = path / key
        if file_digest(target) != fresh["files"][key]:
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)         # os.replace cannot put a file over a directory
            target.parent.mkdir(parents=True, exist_ok=True)
            replace_atomically(target, files[key])
            rewritten.append(key)
    # temporaries of interrupted writes (zarr's *.partial, ours .*.tmp): no batch is running
    for stray in [*path.rglob("*.partial"), *path.rglob(".*.tmp")]:
        stray.unlink(missing_ok=True)
    replace_atomically(path / TEMPLATE_RECORD, _dumps(record))
    return rewritten


# ---------------------------------------------------------------------------- batches
def batch_record(path: Path, start: int) -> Path:
    """The record of the batch that starts at sample ``start``."""
    return path / MANIFEST / f"{start}.json"


def read_region(path: Path, names: list[str], start: int, stop: int) -> dict[str, np.ndarray]:
    group = zarr.open_group(str(path), mode="r", zarr_format=ZARR_FORMAT)
    return {k: np.asarray(group[k][start:stop]) for k in names}


def write_region(path: Path, start: int, arrays: dict[str, np.ndarray], status: np.ndarray,
                 errors: np.ndarray) -> None:
    """Write one batch: outputs and errors first, ``status``, then the batch's record (its
    commit: sizes and sha256 of the chunk files just written)."""
    record = batch_record(path, start)
    # uncommitted while rewriting: an interrupted rewrite reads as pending, not as damaged
    record.unlink(missing_ok=True)
    stop = start + status.size
    layout = zarr_sync(_write_chunks(path, start, stop, {**arrays, "error": errors}, status))
    files = {}
    for name, (ndim, separator, chunk) in layout.items():
        key = _chunk_pattern(name, ndim, separator).format(start // chunk)
        files[key] = file_digest(path / key)
    replace_atomically(record, _dumps({"format": RECORD_FORMAT, "start": int(start), "stop": int(stop),
                                       "files": files}))


async def _write_chunks(path: Path, start: int, stop: int, data: dict[str, np.ndarray],
                        status: np.ndarray) -> dict[str, tuple[int, str, int]]:
    """The chunk writes of :func:`write_region`, concurrently on zarr's event loop (one array at a
    time costs a round trip to it each, about 1.5 ms); ``status`` only once the others are written.
    Returns each array's (ndim, dimension separator, chunk length)."""
    names = [*data, "status"]
    arrays = dict(zip(names, await _all(
        zarr.api.asynchronous.open_array(store=str(path), path=name, mode="r+", zarr_format=ZARR_FORMAT)
        for name in names)))
    region = slice(start, stop)
    await _all(arrays[name].setitem(region, value) for name, value in data.items())
    await arrays["status"].setitem(region, status)
    return {name: (arr.ndim, arr.metadata.dimension_separator, arr.chunks[0]) for name, arr in arrays.items()}


async def _all(coros) -> list:
    """``asyncio.gather``, but every write has ended when one fails (a full disk): none is left
    pending on zarr's loop to be destroyed with it, or to write after the batch has failed."""
    results = await asyncio.gather(*coros, return_exceptions=True)
    for r in results:
        if isinstance(r, BaseException):
            raise r
    return results


def reset_batch(path: Path, start: int, report: VerifyReport) -> None:
    """Make a batch pending: remove its record, its chunk files and temporaries of interrupted
    writes, so that its recomputation writes the same files as a first run (zarr would merge
    a partial last chunk with what it finds)."""
    remove_path(batch_record(path, start))
    index = start // report.batch_size
    for pattern in report.template_record["batch_chunks"].values():
        chunk = path / pattern.format(index)
        remove_path(chunk)        # a file, or a link or directory in its place (damage)
        for stray in chunk.parent.glob(f"{index}.*.partial"):
            stray.unlink(missing_ok=True)
    for stray in (path / MANIFEST).glob(f".{start}.json.*.tmp"):
        stray.unlink(missing_ok=True)


def remove_temporaries(path: Path) -> list[str]:
    """Remove the temporaries of interrupted writes in a store (batch records being written,
    :data:`vbi.rundir.TEMPORARY`, and zarr's partial chunks ``<i>.<hex>.partial``): only while no
    batch of it runs, that is by the holder of the run dir's lock before it submits any.
    Returns the files removed."""
    removed = []
    dirs = [path / MANIFEST, *(d for d in path.iterdir() if d.is_dir() and not d.name.startswith("."))]
    for d in dirs:
        with os.scandir(d) if d.is_dir() else nullcontext([]) as entries:
            stray = [e.name for e in entries if TEMPORARY.match(e.name) or e.name.endswith(".partial")]
        for name in stray:
            remove_path(d / name)
            removed.append(f"{d.name}/{name}")
    return removed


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
        if buf is None or _bytes_digest(buf.to_bytes()) != want:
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


# ---------------------------------------------------------------------- verification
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


def _valid_digest(d) -> bool:
    return d is None or (isinstance(d, dict) and set(d) == {"sha256", "size"})


def _valid_template_record(r) -> bool:
    return (isinstance(r, dict) and r.get("format") == RECORD_FORMAT
            and isinstance(r.get("n_samples"), int) and isinstance(r.get("batch_size"), int) and r["batch_size"] > 0
            and isinstance(r.get("batch_chunks"), dict) and isinstance(r.get("files"), dict)
            and all(_valid_digest(d) for d in r["files"].values()))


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
    attrs = _read_json(p / ".zattrs")
    attrs = attrs if isinstance(attrs, dict) else {}
    record = _read_json(p / TEMPLATE_RECORD)
    record = record if _valid_template_record(record) else None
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
    patterns = record["batch_chunks"]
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
        rec = _read_json(rp)
        if not (isinstance(rec, dict) and rec.get("format") == RECORD_FORMAT and rec.get("start") == start
                and rec.get("stop") == stop and isinstance(rec.get("files"), dict) and set(rec["files"]) == expected
                and all(_valid_digest(d) for d in rec["files"].values())):
            rep.damaged[start] = {f"{MANIFEST}/{start}.json": "unreadable or not this batch's record"}
            continue
        probs = {k: prob for k, want in sorted(rec["files"].items()) if (prob := _compare(p / k, want))}
        if probs:
            rep.damaged[start] = probs
        else:
            committed.append(start)
            rep.records[start] = rec["files"]
    rep.committed, rep.unrecorded = tuple(committed), tuple(unrecorded)
    rep.status = _committed_status(p, rep)
    rep.seconds = time.perf_counter() - t0
    return rep


RESTART = ("Nothing was changed; run with study.restart=true to discard the store and start afresh, or in "
           "another run dir (hydra.run.dir=...)")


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
