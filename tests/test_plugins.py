"""Models from other packages: the ``vbi.models`` entry points, and the example plug-in package
(examples/plugin, a two-axle wagon) installed and run from ``vbi-run``."""
import shutil
import subprocess
import sys
import warnings
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest
import xarray as xr

from vbi import registry
from vbi.solvers import SOLVERS
from vbi.vehicles import GRAVITY, VEHICLES

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


@pytest.fixture()
def published(monkeypatch):
    """Pretend these entry points are installed."""
    def _publish(*entries):
        eps = tuple(EntryPoint(name=n, value=v, group=registry.ENTRY_POINT_GROUP) for n, v in entries)
        monkeypatch.setattr(registry, "_published", lambda: eps)
    return _publish


def test_an_entry_point_adds_a_model_that_is_loaded_when_named(published):
    published(("solver.moving_load_again", "vbi.solvers.moving_load"),
              ("vehicle.sprung_again", "vbi.vehicles.sprung_mass"))
    assert "moving_load_again" in SOLVERS.names() and "sprung_again" in VEHICLES.names()
    assert "moving_load_again" not in VEHICLES.names()      # each entry is of one kind
    assert SOLVERS.get("moving_load_again") is SOLVERS.get("moving_load")


def test_an_entry_point_cannot_replace_a_model_of_vbi(published):
    published(("vehicle.sprung_mass", "vbi.vehicles.half_car"))
    with pytest.warns(UserWarning, match="vbi.models:vehicle.sprung_mass .* is ignored: vbi has its own"):
        names = VEHICLES.names()
    assert names.count("sprung_mass") == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")            # said once, not at every look-up
        VEHICLES.names()
    assert VEHICLES.get("sprung_mass").__name__ == "vbi.vehicles.sprung_mass"


def test_a_broken_entry_point_is_named_when_it_is_used(published):
    published(("solver.missing", "no_such_package.solver"), ("solver.not_a_solver", "vbi.vehicles.sprung_mass"))
    assert "missing" in SOLVERS.names()           # listing does not import a plug-in
    with pytest.raises(ImportError, match=r"solver.name = 'missing': the entry point vbi.models:solver.missing "
                                          r"\(no_such_package.solver\) does not load"):
        SOLVERS.get("missing")
    with pytest.raises(TypeError, match=r"vbi.models:solver.not_a_solver .* is not a solver: it lacks solve"):
        SOLVERS.get("not_a_solver")


@pytest.mark.slow
def test_the_example_plugin_installs_runs_from_vbi_run_and_joins_the_conformance_suite(tmp_path):
    src, target = tmp_path / "src", tmp_path / "site"
    shutil.copytree(ROOT / "examples" / "plugin", src)      # the build writes next to its sources
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(src)],
                   check=True, timeout=600)
    env = {"PYTHONPATH": str(target), "PATH": str(BIN), "HOME": str(tmp_path)}
    run = subprocess.run([str(BIN / "vbi-run"), "vehicle=two_axle_wagon", "speed_kmh=120",
                          f"hydra.run.dir={tmp_path / 'run'}"], env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    with xr.open_dataset(tmp_path / "run" / "result.nc") as ds:
        assert ds.attrs["vehicle"] == "two_axle_wagon" and ds.sizes["wheel"] == 2
        # at rest each wheelset carries half the body and itself: (22 t / 2 + 1.2 t) g
        static = ds.contact_force.isel(time=0).values
        assert static == pytest.approx([(11000.0 + 1200.0) * GRAVITY] * 2, rel=1e-9)
    # the conformance suite picks the new vehicle up from the registry, unedited
    suite = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                            str(ROOT / "tests" / "test_conformance.py"), "-k", "two_axle_wagon"],
                           env=env, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert suite.returncode == 0 and "1 passed" in suite.stdout, suite.stdout + suite.stderr
