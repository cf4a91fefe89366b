"""The package as users get it: a wheel that works outside the source tree, a module graph
without cycles or private cross-module imports, and a light ``vbi-run`` start-up."""
import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "vbi"


def _module(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> list[tuple[str, list[str], bool]]:
    """(imported module, imported names, at module level) of every import inside vbi."""
    mod = _module(path)
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = []
    tree = ast.parse(path.read_text())
    top = set(map(id, tree.body))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = pkg
            for _ in range(node.level - 1):
                base = base.rpartition(".")[0]
            target = (f"{base}.{node.module}" if node.module else base) if node.level else node.module
            if target and target.split(".")[0] == "vbi":
                out.append((target, [a.name for a in node.names], id(node) in top))
        elif isinstance(node, ast.Import):
            out += [(a.name, [], id(node) in top) for a in node.names if a.name.split(".")[0] == "vbi"]
    return out


MODULES = {_module(p): p for p in PKG.rglob("*.py")}


def test_no_private_names_imported_across_modules():
    bad = [f"{m} imports {n} from {t}" for m, p in MODULES.items() for t, names, _ in _imports(p)
           for n in names if n.startswith("_") and not n.endswith("__") and t != m]
    assert not bad


def test_module_level_imports_have_no_cycles():
    graph = {m: set() for m in MODULES}
    for m, p in MODULES.items():
        for target, names, top in _imports(p):
            if not top:
                continue       # imports inside functions run late and break no cycle
            dep = target if target in MODULES else target.rpartition(".")[0]
            subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
            graph[m] |= ({dep} if dep in MODULES and dep != m else set()) | set(subs)
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = 1
        for d in graph[m]:
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack + [d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    # a package's __init__ that its own submodule imports back is the ordinary package pattern;
    # any other cycle is a defect
    real = [c for c in cycles if not all(x == c[0] or x.startswith(c[0] + ".") or c[0].startswith(x + ".")
                                         for x in c)]
    assert not real


@pytest.mark.slow
def test_vbi_run_imports_no_dask_zarr_or_matplotlib():
    # (xarray itself imports dask.array, when installed, as it creates its first variable)
    code = ("import sys, vbi, vbi.cli; vbi.simulate(vbi.compose(['vehicle=moving_force']));"
            "print(sorted(m for m in ('distributed', 'dask.dataframe', 'zarr', 'matplotlib', 'SALib')"
            " if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"


@pytest.mark.slow
def test_wheel_installs_and_runs_outside_the_source_tree(tmp_path):
    """Build the wheel, install it into a fresh venv and use it from an unrelated directory."""
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(ROOT)],
                   check=True, timeout=600)
    wheel = next(wheels.glob("vbi-*.whl"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    bin_ = venv / "bin"
    subprocess.run([str(bin_ / "python"), "-m", "pip", "install", "-q", str(wheel)], check=True, timeout=1800)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VBI_STUDY_PATH")}

    def run(*cmd):
        p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=work, env=env, timeout=900)
        assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
        return p.stdout + p.stderr

    code = ("import vbi, pathlib; cfg = vbi.compose(['vehicle=rail_car_10dof', 'solver=embs']);"
            "print(vbi.__file__, cfg.solver.beta, cfg.vehicle.body_mass)")
    out = run(bin_ / "python", "-c", code)
    assert str(venv) in out and "0.25 34230.0" in out and str(ROOT) not in out
    out = run(bin_ / "vbi-run", "vehicle=rail_car_10dof", "speed_kmh=200", f"hydra.run.dir={work / 'run'}")
    assert (work / "run" / "result.nc").exists() and "peak_midspan_displacement" in out
    out = run(bin_ / "vbi-study", "study=thesis_speed", "study.workers=1", "study.report=false",
              "study.progress=false", f"hydra.run.dir={work / 'study'}")
    assert "3/3 samples done, 0 failed" in out
