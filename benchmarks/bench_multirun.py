"""Command-line sweeps: ``vbi-run -m`` over 40 speeds with Hydra's basic launcher (one process)
and with ``hydra/launcher=dask`` (a LocalCluster of 2 workers), then ``vbi-collect`` of the
sweep.  Wall time of each command from its start, as a user sees it: the imports, vbi's check
of every job, Hydra's compositions, the runs and their ``result.nc``.

Run: ``.venv/bin/python benchmarks/bench_multirun.py [n_jobs]``.
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def timed(*argv: str) -> float:
    """Seconds a command takes; raises if it fails."""
    t0 = time.perf_counter()
    proc = subprocess.run([str(BIN / argv[0]), *argv[1:]], capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(argv)} failed:\n{proc.stderr[-2000:]}")
    return time.perf_counter() - t0


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    sweep = f"speed_kmh=range(100,{100 + 5 * n},5)"
    with tempfile.TemporaryDirectory() as d:
        for name, launcher in (("basic", []), ("dask", ["hydra/launcher=dask"])):
            out = Path(d) / name
            wall = timed("vbi-run", "-m", *launcher, sweep, f"hydra.sweep.dir={out}")
            print(f"vbi-run -m, {name} launcher: {n} jobs in {wall:.1f} s ({1e3 * wall / n:.0f} ms a job)")
        wall = timed("vbi-collect", str(Path(d) / "basic"))
        print(f"vbi-collect: {n} jobs in {wall:.1f} s ({1e3 * wall / n:.0f} ms a job)")


if __name__ == "__main__":
    main()
