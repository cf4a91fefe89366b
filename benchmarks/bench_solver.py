"""Benchmark: ms per run of rail_car_10dof at 200 km/h on thesis_25m, default accuracy, warm.

Run with ``make bench`` (or ``.venv/bin/python benchmarks/bench_solver.py``).  Reports the
end-to-end ``vbi.simulate`` time (config validation, model build from the per-process cache,
solve, dataset) and the solver-only time, for each solver and for the full FE bridge.
Target: <= 10 ms per run end to end for the default solver on a 2-core machine.
"""
from __future__ import annotations

import time

import numpy as np

import vbi
from vbi.solvers import solve
from vbi.system import build_system

CASE = ["vehicle=rail_car_10dof", "speed_kmh=200", "bridge=thesis_25m"]


def best_ms(fn, repeat: int = 7, number: int = 10) -> float:
    """Best-of-``repeat`` mean wall time of ``number`` calls, in ms (warm: one call first)."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return 1e3 * min(times)


def main() -> None:
    print(f"case: {' '.join(CASE)}")
    print(f"{'solver':<12} {'bridge':<14} {'steps':>6} {'simulate ms':>12} {'solve ms':>9} {'peak mm':>9}")
    for extra, label in (([], "modal (auto)"), (["bridge.modes=full"], "full FE")):
        for method in ("lagrange", "coupled", "embs", "moving_load"):
            cfg = vbi.compose([*CASE, f"solver={method}", *extra])
            system = build_system(cfg)
            ds = vbi.simulate(cfg)
            t_sim = best_ms(lambda: vbi.simulate(cfg))
            t_solve = best_ms(lambda: solve(system, method))
            print(f"{method:<12} {label:<14} {system.t.size:>6} {t_sim:>12.2f} {t_solve:>9.2f} "
                  f"{float(ds.peak_midspan_displacement) * 1e3:>9.4f}")
    np.set_printoptions(precision=4)


if __name__ == "__main__":
    main()
