"""Shared fixtures: configuration composition is tested here once and reused."""
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import vbi  # noqa: E402

# The thesis beam (Table 4-3) and its closed-form values (shared/docs/references.md)
L, E, I, MASS = 25.0, 2.87e9, 2.9, 2303.0
EI = E * I
F1 = (np.pi / (2 * L**2)) * np.sqrt(EI / MASS)   # 4.77785 Hz
P_SPRUNG = 5750.0 * 9.81


@pytest.fixture(scope="session")
def run():
    """``run(*overrides) -> Dataset``: compose and simulate."""
    def _run(*overrides):
        return vbi.simulate(vbi.compose(list(overrides)))
    return _run


def test_default_config_composes():
    cfg = vbi.compose([])
    assert cfg.bridge.name == "thesis_25m"
    assert cfg.vehicle.type == "sprung_mass"
    assert cfg.track.type == "smooth"
    assert cfg.solver.name == "lagrange"
    assert cfg.speed_kmh == 100.0


@pytest.mark.parametrize("group,preset", [("vehicle", "rail_car_10dof"), ("vehicle", "moving_force"),
                                          ("vehicle", "generic"), ("track", "class4"), ("solver", "embs"),
                                          ("bridge", "continuous_2x25m")])
def test_presets_compose(group, preset):
    cfg = vbi.compose([f"{group}={preset}"])
    assert cfg[group] is not None


# ------------------------------------------------------------------------------ studies
TESTS_DIR = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def study_env(tmp_path_factory):
    """Files the test models (tests/study_models.py) read: a failure flag and a call log."""
    d = tmp_path_factory.mktemp("study_env")
    return {"VBI_TEST_FAIL_FLAG": str(d / "fail.flag"), "VBI_TEST_CALLS": str(d / "calls.log")}


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory, study_env):
    """A real Dask scheduler and two worker processes, started as separate processes on
    loopback (as a scheduler started by hand or by dask-jobqueue would be)."""
    from distributed import Client

    d = tmp_path_factory.mktemp("dask")
    addr = f"tcp://127.0.0.1:{free_port()}"
    env = {**os.environ, **study_env, "PYTHONPATH": os.pathsep.join([str(TESTS_DIR), os.environ.get("PYTHONPATH", "")])}
    logs = open(d / "dask.log", "w")
    procs = [subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", addr.rsplit(":", 1)[1],
                               "--no-dashboard"], env=env, stdout=logs, stderr=logs)]
    procs.append(subprocess.Popen([str(BIN / "dask"), "worker", addr, "--nworkers", "2", "--nthreads", "1",
                                   "--no-dashboard", "--local-directory", str(d)], env=env, stdout=logs, stderr=logs))
    try:
        deadline = time.time() + 90
        while True:
            try:
                with Client(addr, timeout="2s") as c:
                    c.wait_for_workers(2, timeout=60)
                break
            except (OSError, TimeoutError):
                if time.time() > deadline:
                    raise
                time.sleep(0.5)
        yield addr
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(20)
            except subprocess.TimeoutExpired:
                p.kill()
        logs.close()


def test_every_shipped_study_composes_and_validates():
    from vbi.study import compose_study, load_study
    from vbi.study.spec import STUDIES_DIR

    names = sorted(p.stem for p in STUDIES_DIR.glob("*.yaml"))
    assert "sobol_rail_car" in names
    for name in names:
        spec = load_study(compose_study(name))
        assert spec.name == name and spec.n_samples > 0
