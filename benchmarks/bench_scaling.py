"""How a run's cost grows: against the number of axles, the retained bridge modes and the time
steps (the README's cost tables).  Warm, 2-core machine; each figure is the best of a few repeats.

- axles: a train of 1, 4, 16 and 50 identical quarter cars (300 kg wheel, 5 m apart) at
  200 km/h on the 25 m thesis bridge; ``lagrange``, ``coupled`` and ``moving_load``;
- modes: the rail car at 200 km/h with ``bridge.modes`` 5, 10, 20, 40 and the full FE model
  (``lagrange``, ``coupled``, ``embs``);
- time steps: the rail car with ``solver.dt`` 1, 1/2, 1/4, 1/8 of the automatic one;
- a train of 4 rail cars (``vehicle=train vehicle.n_cars=4``) against one car, end to end
  (target: <= 4x one car), in fresh processes with glibc's malloc defaults and with freed memory
  kept as vbi's own processes keep it (``vbi.allocator``).

Columns: steps, the end-to-end ``vbi.simulate`` time and the solver's own (the compiled loop and
its set-up), and the solver time per step.  Run: ``.venv/bin/python benchmarks/bench_scaling.py``
(or name the tables: ``bench_scaling.py train``).
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_solver import best_ms  # noqa: E402

import vbi  # noqa: E402
from vbi.allocator import keep_freed_memory  # noqa: E402
from vbi.solvers import solve  # noqa: E402
from vbi.system import build_system, plain  # noqa: E402

TARGET_TRAIN = 4.0   # a 4-car train of 10-DOF cars against one car, end to end
CAR = {"preset": "sprung_mass", "wheel_mass": 300.0, "damping": 2.0e4, "coupling": 5.0}


def _row(label: str, cfg: dict, method: str, repeat: int = 3) -> None:
    system = build_system(cfg)
    sim = best_ms(lambda: vbi.simulate(cfg), repeat=repeat, number=2)
    sol = best_ms(lambda: solve(system, method), repeat=repeat, number=2)
    print(f"| {label} | {method} | {system.t.size} | {system.bridge.n_q} | {sim:.1f} | {sol:.1f} | "
          f"{1e3 * sol / system.t.size:.2f} |")


def _header(first: str) -> None:
    print(f"\n| {first} | solver | steps | bridge DOFs | simulate ms | solve ms | solve µs/step |")
    print("|---|---|---:|---:|---:|---:|---:|")


def axles() -> None:
    _header("axles")
    for n in (1, 4, 16, 50):
        base = plain(vbi.compose(["vehicle=train", "speed_kmh=200"]))
        base["vehicle"] = {**base["vehicle"], "cars": None, "car": CAR, "n_cars": n, "coupling": 5.0}
        for method in ("lagrange", "coupled", "moving_load"):
            cfg = {**base, "solver": plain(vbi.compose([f"solver={method}"]))["solver"]}
            _row(str(n), cfg, method, repeat=2 if n >= 16 else 3)


def modes() -> None:
    _header("modes")
    for m in (5, 10, 20, 40, "full"):
        for method in ("lagrange", "coupled", "embs"):
            cfg = plain(vbi.compose(["vehicle=rail_car_10dof", "speed_kmh=200", f"bridge.modes={m}",
                                     f"solver={method}"]))
            _row(str(m), cfg, method)


def steps() -> None:
    _header("dt / auto")
    auto = build_system(vbi.compose(["vehicle=rail_car_10dof", "speed_kmh=200"])).dt
    for k in (1, 2, 4, 8):
        for method in ("lagrange", "coupled"):
            cfg = plain(vbi.compose(["vehicle=rail_car_10dof", "speed_kmh=200", f"solver={method}",
                                     f"solver.dt={auto / k}"]))
            _row(f"1/{k}", cfg, method)


def train() -> None:
    """The train against one car, each setting of glibc's allocator in a fresh process (a process
    that has freed larger arrays before keeps more memory itself)."""
    print("\nrail_car_10dof at 200 km/h on thesis_25m, end to end (vbi.simulate), each in a fresh process:")
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    for mode in ("defaults", "kept"):
        out = subprocess.run([sys.executable, __file__, "_train", mode], env=env, capture_output=True, text=True)
        print(out.stdout.rstrip() or out.stderr[-2000:])


def _train(mode: str) -> None:
    if mode == "kept":
        keep_freed_memory()
    label = {"defaults": "glibc's malloc defaults (a program importing vbi)",
             "kept": "freed memory kept (vbi-run, vbi-study and their workers: vbi.allocator)"}[mode]
    print(f"{label}:")
    one = plain(vbi.compose(["vehicle=rail_car_10dof", "speed_kmh=200"]))
    four = plain(vbi.compose(["vehicle=train", "vehicle.n_cars=4", "speed_kmh=200"]))
    for method in ("lagrange", "coupled"):
        sol = plain(vbi.compose([f"solver={method}"]))["solver"]
        ms = [best_ms(lambda cfg=cfg: vbi.simulate({**cfg, "solver": sol}), repeat=7, number=3) for cfg in (one, four)]
        steps = [build_system(cfg).t.size for cfg in (one, four)]
        print(f"  {method:<9} one car {ms[0]:6.1f} ms ({steps[0]} steps), 4 cars {ms[1]:6.1f} ms ({steps[1]} steps): "
              f"{ms[1] / ms[0]:.1f}x (target <= {TARGET_TRAIN:g}x)")


if __name__ == "__main__":
    if sys.argv[1:2] == ["_train"]:
        _train(sys.argv[2])
        sys.exit()
    # ``bench_scaling.py [axles] [modes] [steps] [train]``: the named tables only (default: all)
    tables = {"axles": axles, "modes": modes, "steps": steps, "train": train}
    unknown = sorted(set(sys.argv[1:]) - set(tables))
    if unknown:
        sys.exit(f"unknown table {', '.join(unknown)}: choose from {', '.join(tables)}")
    for name in sys.argv[1:] or tables:
        tables[name]()
