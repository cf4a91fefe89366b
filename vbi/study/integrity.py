"""The integrity records of a study store: sha256 of every file, written with the files.

Records (``study.zarr/.manifest/``, JSON, sorted keys, no time stamps: two runs of a study give
byte-identical stores):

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
creating and repairing a store write the same bytes.  The records are checked by
:mod:`vbi.study.verify`; a damaged batch is made pending again by :func:`reset_batch`.
"""
from __future__ import annotations

import errno
import hashlib
import json
import os
import secrets
import shutil
import stat
from contextlib import nullcontext
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr
from zarr.core.sync import sync as zarr_sync

from ..rundir import TEMPORARY
from ..validate import ConfigError
from .layout import MANIFEST, ZARR_FORMAT, chunk_pattern, encoding, write_chunks

if TYPE_CHECKING:
    from .verify import VerifyReport

TEMPLATE_RECORD = f"{MANIFEST}/template.json"
RECORD_FORMAT = 1
# Test hook: "template" makes create() stop halfway through writing the template files, as a
# kill would; the test suite sets it, nothing else should.
FAULT_ENV = "VBI_TEST_FAULT"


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


def bytes_digest(data: bytes) -> dict:
    """``{"sha256", "size"}`` of bytes in memory, as :func:`file_digest` gives them for a file."""
    return {"sha256": hashlib.sha256(data).hexdigest(), "size": len(data)}


def _dumps(record: dict) -> bytes:
    return (json.dumps(record, sort_keys=True, indent=1) + "\n").encode()


def read_json(path: Path):
    """The JSON content of a file, None if it cannot be read or parsed."""
    try:
        return json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None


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
    chunks = {name: chunk_pattern(name, ds[name].ndim,
                                  json.loads(files[f"{name}/.zarray"]).get("dimension_separator", "."))
              for name in lazy}
    record = {"format": RECORD_FORMAT, "study": ds.attrs["study"], "fingerprint": ds.attrs["fingerprint"],
              "n_samples": int(ds.sizes["sample"]), "batch_size": int(batch), "batch_chunks": chunks,
              "files": {k: bytes_digest(v) for k, v in files.items()}}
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


def valid_batch_record(rec, start: int, stop: int, expected: set[str]) -> bool:
    """Whether ``rec`` is the record of the batch ``start:stop`` with the chunk files ``expected``."""
    return (isinstance(rec, dict) and rec.get("format") == RECORD_FORMAT and rec.get("start") == start
            and rec.get("stop") == stop and isinstance(rec.get("files"), dict) and set(rec["files"]) == expected
            and all(_valid_digest(d) for d in rec["files"].values()))


def valid_template_record(r) -> bool:
    """Whether ``r`` is a template record as :func:`render_template` writes them."""
    return (isinstance(r, dict) and r.get("format") == RECORD_FORMAT
            and isinstance(r.get("n_samples"), int) and isinstance(r.get("batch_size"), int) and r["batch_size"] > 0
            and isinstance(r.get("batch_chunks"), dict) and isinstance(r.get("files"), dict)
            and all(_valid_digest(d) for d in r["files"].values()))


def _valid_digest(d) -> bool:
    return d is None or (isinstance(d, dict) and set(d) == {"sha256", "size"})


def write_region(path: Path, start: int, arrays: dict[str, np.ndarray], status: np.ndarray,
                 errors: np.ndarray) -> None:
    """Write one batch: outputs and errors first, ``status``, then the batch's record (its
    commit: sizes and sha256 of the chunk files just written)."""
    record = batch_record(path, start)
    # uncommitted while rewriting: an interrupted rewrite reads as pending, not as damaged
    record.unlink(missing_ok=True)
    stop = start + status.size
    layout = zarr_sync(write_chunks(path, start, stop, {**arrays, "error": errors}, status))
    files = {}
    for name, (ndim, separator, chunk) in layout.items():
        key = chunk_pattern(name, ndim, separator).format(start // chunk)
        files[key] = file_digest(path / key)
    replace_atomically(record, _dumps({"format": RECORD_FORMAT, "start": int(start), "stop": int(stop),
                                       "files": files}))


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
