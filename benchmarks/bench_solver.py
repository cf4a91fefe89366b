"""Benchmark: ms per run of rail_car_10dof at 200 km/h on thesis_25m, default accuracy, warm.

Run with ``make bench`` (or ``.venv/bin/python benchmarks/bench_solver.py``).  Reports the
end-to-end ``vbi.simulate`` time (config validation, model build from the per-process cache,
solve, dataset) and the solver-only time, for each solver and for the full FE bridge.
Targets (end to end, modal bridge): ``lagrange`` <= 2 ms, ``coupled`` and ``embs`` <= 10 ms; the
time loop <= 1.2 us per step.

The contact-law table times the same run with ``vehicle.contact`` = rigid, hertz and linear for
the two solvers that support them, each at its automatic discretisation (a contact spring adds
the wheel-on-spring frequency, about 166 Hz here, to the time step and the retained modes).
Target: hertz at most 2x the rigid run with the same solver.

``--first-run`` instead times each solver's first run in a new process with an empty numba cache
(the compilation a fresh environment pays once), ``--repeat N`` times (the best is reported).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

CASE = ["vehicle=rail_car_10dof", "speed_kmh=200", "bridge=thesis_25m"]
METHODS = ("lagrange", "coupled", "embs", "moving_load")
TARGET_MS = {"lagrange": 2.0, "coupled": 10.0, "embs": 10.0}   # end to end, modal bridge
TARGET_US_PER_STEP = 1.2                                       # the lagrange time loop

# run in the child process: import time, then the first vbi.simulate of one solver
_FIRST_RUN = """
import sys, time
t0 = time.perf_counter()
import vbi
t1 = time.perf_counter()
vbi.simulate(vbi.compose(sys.argv[1:]))
print(t1 - t0, time.perf_counter() - t1)
"""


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


def warm() -> None:
    import vbi
    from vbi.solvers import solve
    from vbi.system import build_system

    print(f"case: {' '.join(CASE)}")
    print(f"{'solver':<12} {'bridge':<14} {'steps':>6} {'simulate ms':>12} {'target':>7} {'solve ms':>9} "
          f"{'us/step':>8} {'peak mm':>9}")
    for extra, label in (([], "modal (auto)"), (["bridge.modes=full"], "full FE")):
        for method in METHODS:
            cfg = vbi.compose([*CASE, f"solver={method}", *extra])
            system = build_system(cfg)
            ds = vbi.simulate(cfg)
            t_sim = best_ms(lambda cfg=cfg: vbi.simulate(cfg))
            t_solve = best_ms(lambda system=system, method=method: solve(system, method))
            target = f"<= {TARGET_MS[method]:g}" if method in TARGET_MS and not extra else ""
            print(f"{method:<12} {label:<14} {system.t.size:>6} {t_sim:>12.2f} {target:>7} {t_solve:>9.2f} "
                  f"{1e3 * t_solve / (system.t.size - 1):>8.2f} {float(ds.peak_midspan_displacement) * 1e3:>9.4f}")
    print(f"(target for the lagrange time loop: <= {TARGET_US_PER_STEP} us/step)")


def contact_laws() -> None:
    import vbi
    from vbi.system import build_system

    print(f"\ncontact laws, case: {' '.join(CASE)} (target: hertz <= 2x rigid, same solver)")
    print(f"{'solver':<10} {'contact':<8} {'steps':>6} {'modes':>6} {'simulate ms':>12} {'x rigid':>8}")
    for method in ("lagrange", "coupled"):
        rigid_ms = None
        for law in ("rigid", "hertz", "linear"):
            cfg = vbi.compose([*CASE, f"solver={method}", f"vehicle.contact={law}"])
            system = build_system(cfg)
            ms = best_ms(lambda cfg=cfg: vbi.simulate(cfg), repeat=5, number=5)
            rigid_ms = rigid_ms or ms
            print(f"{method:<10} {law:<8} {system.t.size:>6} {system.bridge.n_q:>6} {ms:>12.2f} {ms / rigid_ms:>8.2f}")


def first_run(repeat: int) -> None:
    print(f"case: {' '.join(CASE)}; each solver alone in a new process, empty numba cache")
    print(f"{'solver':<12} {'import s':>9} {'first run s':>12}")
    for method in METHODS:
        runs = []
        for _ in range(repeat):
            with tempfile.TemporaryDirectory() as cache:
                env = {**os.environ, "NUMBA_CACHE_DIR": cache}
                out = subprocess.run([sys.executable, "-c", _FIRST_RUN, *CASE, f"solver={method}"], env=env,
                                     check=True, capture_output=True, text=True).stdout
            runs.append([float(x) for x in out.split()[-2:]])
        t_import, t_run = np.min(runs, axis=0)
        print(f"{method:<12} {t_import:>9.2f} {t_run:>12.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first-run", action="store_true", help="time first runs with an empty numba cache")
    parser.add_argument("--repeat", type=int, default=1, help="first runs per solver (best reported)")
    args = parser.parse_args()
    if args.first_run:
        first_run(args.repeat)
    else:
        warm()
        contact_laws()


if __name__ == "__main__":
    main()
