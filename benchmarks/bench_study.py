"""Study throughput: ``sobol_rail_car`` at N = 256 (2560 rail-car runs) on 1 and 2 workers.

Targets: >= 350 runs/s on 2 workers (store writes included), >= 1.8x from 1 to 2 workers, and
at most 15 % of a sample's time outside its compiled time loop.  Reported: the evaluation rate
(first batch submitted to last batch written; the workers import vbi while the LocalCluster
starts), the wall time including the cluster start and the sensitivity analysis, and one
process's cost of a sample split into the time loop and the rest.
Run: ``make bench`` (or ``.venv/bin/python benchmarks/bench_study.py [N]``).
"""
from __future__ import annotations

import logging
import sys
import tempfile
import time

from vbi.solvers import solve
from vbi.study import compose_study, load_study, run_study
from vbi.study.batch import run_batch
from vbi.study.design import sample
from vbi.study.layout import factor_columns
from vbi.study.runner import log
from vbi.study.spec import apply_values
from vbi.system import build_system

TARGET_RATE = 350      # runs/s on 2 workers
TARGET_SCALING = 1.8   # evaluation rate, 2 workers against 1
TARGET_OVERHEAD = 15   # [%] of a sample outside the time loop


class _Rate:
    """Picks the evaluation rate from the runner's log line."""

    def __init__(self):
        self.rate = float("nan")

    def __call__(self, record):
        msg = record.getMessage()
        if msg.startswith("evaluated at"):
            self.rate = float(msg.split()[2])
        # the index tables and convergence of the analysis are the study's output, not the benchmark's
        return record.levelno > logging.INFO or msg.startswith(("evaluated at", "started a LocalCluster"))


def bench(n: int, workers: int) -> tuple[float, float, int]:
    spec = load_study(compose_study("sobol_rail_car", [f"study.n={n}", f"study.workers={workers}",
                                                       "study.progress=false"]))
    grab = _Rate()
    log.addFilter(grab)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        run_study(spec, d)
        wall = time.perf_counter() - t0
    log.removeFilter(grab)
    return grab.rate, wall, spec.n_samples


def overhead(n: int = 400) -> tuple[float, float]:
    """ms per sample of ``n`` samples evaluated in this process (no store), and ms of it in the
    solver (the compiled time loop and its few array set-ups)."""
    spec = load_study(compose_study("sobol_rail_car", ["study.n=64"]))
    X = sample(spec.design, list(spec.factors), spec.n, spec.seed, second_order=spec.second_order,
               morris_levels=spec.morris_levels)[:n]
    run_batch(spec, 0, X[:20], None, None, False)           # warm: caches and compiled kernels
    t0 = time.perf_counter()
    run_batch(spec, 0, X, None, None, False)
    total = (time.perf_counter() - t0) / len(X)
    cols, method = factor_columns(spec, X), spec.base["solver"]["name"]
    loop = 0.0
    for i in range(len(X)):
        system = build_system(apply_values(spec.base, {f: cols[f.name][i] for f in spec.factors}))
        t0 = time.perf_counter()
        solve(system, method)
        loop += time.perf_counter() - t0
    return 1e3 * total, 1e3 * loop / len(X)


def main() -> None:
    logging.basicConfig(level=logging.WARNING)
    log.setLevel(logging.INFO)
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 256
    bench(8, 1)   # warm the numba cache on disk (first run of a fresh clone compiles)
    res = {w: bench(n, w) for w in (1, 2)}
    for w, (rate, wall, runs) in res.items():
        target = f" (target >= {TARGET_RATE} on 2)" if w == 2 else ""
        print(f"sobol_rail_car N={n}: {runs} runs on {w} worker(s): {rate:7.1f} runs/s evaluation{target}, "
              f"{runs / wall:7.1f} runs/s wall ({wall:.1f} s incl. cluster start and sensitivity)")
    print(f"scaling 1 -> 2 workers: {res[2][0] / res[1][0]:.2f}x evaluation (target >= {TARGET_SCALING}x), "
          f"{res[1][1] / res[2][1]:.2f}x wall")
    total, loop = overhead()
    print(f"one sample in one process: {total:.2f} ms, of which the solver {loop:.2f} ms; outside it "
          f"{100 * (1 - loop / total):.0f} % (target <= {TARGET_OVERHEAD} %)")


if __name__ == "__main__":
    main()
