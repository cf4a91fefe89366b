"""Shared fixtures: configuration composition is tested here once and reused."""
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
