"""Run directories: one writing process at a time, and files that appear whole or not at all.

- :func:`exclusive` holds a lock on a run dir for the whole run (``vbi-run``, ``vbi-study``,
  ``vbi-report``).  The lock is an ``fcntl`` lock on ``<run dir>/.vbi.lock`` (removed when the run ends): the
  kernel drops it when its process dies, so a stale lock (a killed run) is simply taken over,
  and a second process on a busy dir stops at once with the holder's pid, command and start
  time.  Its holder removes the temporaries that killed runs left (:func:`clean_temporaries`);
  a run dir that cannot be written, or a full disk, is one ConfigError, not a traceback (and
  leaves no empty lock file); :func:`writer` tells a reader who is writing a run dir.
- :func:`temporary` names a temporary file unique to this process beside its target, and
  ``os.replace`` moves it into place atomically, so a reader never sees a half-written file
  and a failed run leaves an existing file as it was.
- :func:`write_hydra_dir` writes Hydra's record of a run (``.hydra/``: config, hydra config,
  overrides) only once the run has succeeded, replacing an older record in one rename.
"""
from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import secrets
import shutil
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .validate import ConfigError

LOCK = ".vbi.lock"
_HELD: dict[Path, int] = {}     # run dirs this process holds (re-entrant: a study builds its report)


class Busy(ConfigError):
    """Another process holds the run dir."""


def make_dirs(path: Path, made: list[Path]) -> None:
    """Make ``path`` and its missing parents, appending each folder made to ``made`` as it is
    made (so that a caller can remove them again); NotADirectoryError naming the first
    existing ancestor if that is not a folder."""
    missing = []
    while not path.exists() and path != path.parent:
        missing.append(path)
        path = path.parent
    if not path.is_dir():
        raise NotADirectoryError(str(path))
    for d in reversed(missing):
        d.mkdir()
        made.append(d)


def temporary(path: str | Path) -> Path:
    """A temporary name beside ``path``, unique to this process and call."""
    p = Path(path)
    return p.with_name(f".{p.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


# a run dir the file system does not let this process write
READ_ONLY = (errno.EROFS, errno.EACCES, errno.EPERM)
# what a write in a run dir can fail with that is the file system's, not vbi's
STORAGE = (errno.ENOSPC, errno.EDQUOT, errno.EROFS)


@contextmanager
def exclusive(run_dir: str | Path, prog: str, read_only: bool = False) -> Iterator[Path]:
    """Hold the run dir's lock while the block runs; ConfigError if another process holds it.

    On acquiring it, the temporaries that killed runs left in the run dir are removed
    (:func:`clean_temporaries`).  A run dir that cannot be written is a ConfigError saying so,
    unless ``read_only`` (a command that only reads: it runs without the lock).  A full disk
    or a read-only file system met inside the block (an ``OSError``) becomes a ConfigError
    naming the run dir, that what was written before is kept, and what to do.
    """
    d = Path(run_dir).resolve()
    if not d.is_dir():          # nothing there to protect (a new dir is created by the run itself)
        yield d
        return
    if d in _HELD:
        _HELD[d] += 1
        try:
            yield d
        finally:
            _HELD[d] -= 1
        return
    fd = _lock(d, prog, read_only)
    if fd is None:
        yield d
        return
    _HELD[d] = 1
    try:
        clean_temporaries(d)
        yield d
    except OSError as exc:
        if exc.errno not in STORAGE:
            raise
        raise ConfigError(f"{d}: {exc.strerror} while {prog} was writing {exc.filename or 'into it'}; what was "
                          "written before is kept. Free space on its device (or make it writable) and run the same "
                          "command again") from None
    finally:
        del _HELD[d]
        (d / LOCK).unlink(missing_ok=True)    # while still locked: a waiting opener sees the inode change
        os.close(fd)


def _lock(d: Path, prog: str, read_only: bool) -> int | None:
    """Take the lock of run dir ``d`` and write who holds it; the lock's file descriptor, or None
    for a ``read_only`` command in a run dir that cannot be written."""
    path = d / LOCK
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            if exc.errno not in (*READ_ONLY, errno.ENOSPC, errno.EDQUOT):
                raise
            if read_only and exc.errno in READ_ONLY:
                return None      # nobody can write there: there is nothing to guard
            raise ConfigError(_unwritable(d, prog, exc)) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = _holder(fd)
            os.close(fd)
            if exc.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            raise Busy(f"{d} is in use by {holder}; wait for it to finish or choose another run dir "
                       "(hydra.run.dir=...)") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)            # the holder removed the file as we opened it: lock the new one
    info = {"pid": os.getpid(), "host": socket.gethostname(), "command": prog,
            "argv": sys.argv[1:], "started": time.strftime("%Y-%m-%d %H:%M:%S")}
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(info).encode(), 0)
    except OSError as exc:      # a full disk: no empty lock file is left behind
        path.unlink(missing_ok=True)
        os.close(fd)
        raise ConfigError(_unwritable(d, prog, exc)) from None
    return fd


def _unwritable(d: Path, prog: str, exc: OSError) -> str:
    why = exc.strerror or str(exc)
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return (f"{d}: cannot write its lock file {LOCK} ({why}); nothing was changed: free space on its "
                "device and run the same command again")
    # a verify writes nothing of its own; Hydra's log file is the one thing it would write there
    hint = ("; give --out DIR to write the report elsewhere" if prog == "vbi-report" else
            "; choose another run dir (hydra.run.dir=...), or only verify its study (study.verify=true "
            "hydra/job_logging=stdout)" if prog == "vbi-study" else "; choose another run dir (hydra.run.dir=...)")
    return f"{d}: cannot be written (creating its lock file {LOCK}: {why}){hint}"


def check_free(run_dir: str | Path) -> None:
    """Raise :class:`Busy` at once if another process holds ``run_dir`` (a quick look before a
    command spends time on validation; :func:`exclusive` is what guards the run).  A run dir
    that cannot be written passes: the command says so if it needs to write."""
    with exclusive(run_dir, "check", read_only=True):
        pass


def writer(run_dir: str | Path) -> str | None:
    """Who holds the run dir's lock if another live process does (``vbi-study (pid 12 on host,
    started ...)``), else None.  Only reads: the lock file exists while a run holds it, or
    after a killed one, whose dead pid (or free lock) says so."""
    d = Path(run_dir).resolve()
    if d in _HELD:
        return None               # this process's own run
    try:
        fd = os.open(d / LOCK, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            info = json.loads(os.pread(fd, 4096, 0) or b"{}")
        except (OSError, ValueError):
            info = {}
        if info.get("host") == socket.gethostname() and not pid_alive(info.get("pid")):
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as exc:
            return _holder(fd) if exc.errno in (errno.EAGAIN, errno.EACCES) else None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def pid_alive(pid) -> bool:
    """Whether a process ``pid`` exists on this host (True when it cannot be told)."""
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True              # it exists, and is another user's
    return True


# a temporary beside its target: ``.<name>.<pid>-<hex>.tmp`` (temporary(), the store's) or
# ``.<name>.<pid>.<hex>.tmp`` (the report's and vbi-collect's), a file or a directory (.hydra)
TEMPORARY = re.compile(r"^\..+\.(\d+)[-.][0-9a-f]{8}\.tmp$")
_TEMPORARY_DIRS = ("", "figures")


def clean_temporaries(run_dir: str | Path, held: bool = True) -> list[Path]:
    """Remove the temporaries that killed runs left in a run dir (and its ``figures/``): any of
    them if this process holds the run dir's lock (``held``: no other run writes there), else
    only those whose process is gone.  Returns what was removed."""
    d = Path(run_dir)
    removed = []
    for sub in _TEMPORARY_DIRS:
        try:
            entries = list(os.scandir(d / sub))
        except OSError:
            continue
        for e in entries:
            m = TEMPORARY.match(e.name)
            if not m or int(m.group(1)) == os.getpid() or (not held and pid_alive(int(m.group(1)))):
                continue
            try:
                if e.is_dir(follow_symlinks=False):
                    shutil.rmtree(e.path)
                else:
                    os.unlink(e.path)
            except OSError:
                continue           # best effort: a temporary left is harmless
            removed.append(Path(e.path))
    return removed


def _holder(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0) or b"{}")
        return (f"{info.get('command', 'another process')} (pid {info.get('pid')} on {info.get('host')}, "
                f"started {info.get('started')})")
    except (OSError, ValueError):
        return "another process"


def write_hydra_dir(run_dir: str | Path, cfg) -> None:
    """Write Hydra's record of this run (``.hydra/config.yaml``, ``hydra.yaml``, ``overrides.yaml``)
    into ``run_dir`` in one rename, replacing an older record."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    hc = HydraConfig.get()
    d = Path(run_dir)
    tmp = temporary(d / ".hydra")
    tmp.mkdir()
    OmegaConf.save(cfg, tmp / "config.yaml", resolve=False)
    OmegaConf.save({"hydra": hc}, tmp / "hydra.yaml", resolve=False)
    OmegaConf.save(OmegaConf.create(list(hc.overrides.task)), tmp / "overrides.yaml")
    old = d / ".hydra"
    if old.exists():
        stale = temporary(old)
        os.replace(old, stale)
        os.replace(tmp, old)
        shutil.rmtree(stale, ignore_errors=True)
    else:
        os.replace(tmp, old)
