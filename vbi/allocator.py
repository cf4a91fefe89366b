"""glibc's ``malloc`` settings of vbi's own processes: freed memory is kept for the next run.

A run allocates its histories and tables afresh and frees them when it is done; the next run
allocates the same sizes again.  With glibc's defaults an array above the mmap threshold (128 KiB
at first, then the largest array freed so far) is mapped afresh and unmapped when freed, and the
free top of the heap is given back to the system once it exceeds twice that threshold.  A 4-car
train frees about 5.5 MiB of arrays of up to 1.5 MiB a run, more than the 3 MiB kept: every run
faulted in about 2 200 zero-filled pages again, 2-3 ms of a 12 ms run (one car's 1.2 MiB stays
below the limit).  Fixed thresholds keep the memory in the process, and the next run reuses it.

vbi sets them in the processes it starts or runs as a command (``vbi-run``, ``vbi-study``, the
workers of the LocalClusters it starts), not in a program that imports it: the settings are the
whole process's.  A program can call :func:`keep_freed_memory` itself.  A ``MALLOC_*`` variable
set in the environment is left as it is, in this process and in the workers.  Elsewhere than on
glibc (musl, macOS) nothing changes.
"""
from __future__ import annotations

import ctypes
import os
import platform

MMAP_THRESHOLD = 32 << 20    # [bytes] arrays up to this size come from the heap, not from a fresh mapping
TRIM_THRESHOLD = 128 << 20   # [bytes] free heap kept before any is given back to the system
SETTINGS = {"MALLOC_MMAP_THRESHOLD_": MMAP_THRESHOLD, "MALLOC_TRIM_THRESHOLD_": TRIM_THRESHOLD}
_MALLOPT = {"MALLOC_MMAP_THRESHOLD_": -3, "MALLOC_TRIM_THRESHOLD_": -1}   # glibc's M_MMAP_THRESHOLD, M_TRIM_THRESHOLD


def keep_freed_memory() -> bool:
    """Set :data:`SETTINGS` in this process with glibc's ``mallopt``, each unless the environment
    sets it; True if both hold now (set here or by the environment)."""
    if platform.system() != "Linux" or platform.libc_ver()[0] != "glibc":
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    ok = True
    for name, value in SETTINGS.items():
        if name not in os.environ:
            ok = libc.mallopt(_MALLOPT[name], value) == 1 and ok
    return ok


def worker_environ() -> dict[str, str | None]:
    """Dask configuration that starts a LocalCluster's workers with :data:`SETTINGS`.

    Dask itself starts them with ``MALLOC_TRIM_THRESHOLD_=65536``, which also pins the mmap
    threshold at 128 KiB: every array above it would be mapped afresh in every sample.  A
    variable of the user's environment is inherited instead (Dask's own value removed)."""
    key = "distributed.nanny.pre-spawn-environ."
    return {key + name: None if name in os.environ else str(value) for name, value in SETTINGS.items()}
