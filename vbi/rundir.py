"""Run directories: one writing process at a time, and files that appear whole or not at all.

- :func:`exclusive` holds a lock on a run dir for the whole run (``vbi-run``, ``vbi-study``,
  ``vbi-report``).  The lock is an ``fcntl`` lock on ``<run dir>/.vbi.lock`` (removed when the run ends): the
  kernel drops it when its process dies, so a stale lock (a killed run) is simply taken over,
  and a second process on a busy dir stops at once with the holder's pid, command and start
  time.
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
import secrets
import shutil
import socket
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .validate import ConfigError

LOCK = ".vbi.lock"
_HELD: dict[Path, int] = {}     # run dirs this process holds (re-entrant: a study builds its report)


class Busy(ConfigError):
    """Another process holds the run dir."""


def temporary(path: str | Path) -> Path:
    """A temporary name beside ``path``, unique to this process and call."""
    p = Path(path)
    return p.with_name(f".{p.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


@contextmanager
def exclusive(run_dir: str | Path, prog: str) -> Iterator[Path]:
    """Hold the run dir's lock while the block runs; ConfigError if another process holds it."""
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
    path = d / LOCK
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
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
    os.ftruncate(fd, 0)
    os.pwrite(fd, json.dumps(info).encode(), 0)
    _HELD[d] = 1
    try:
        yield d
    finally:
        del _HELD[d]
        path.unlink(missing_ok=True)    # while still locked: a waiting opener sees the inode change
        os.close(fd)


def check_free(run_dir: str | Path) -> None:
    """Raise :class:`Busy` at once if another process holds ``run_dir`` (a quick look before a
    command spends time on validation; :func:`exclusive` is what guards the run)."""
    with exclusive(run_dir, "check"):
        pass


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
