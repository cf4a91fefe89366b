"""The asymptotic expansion of the bridge response in the frequency ratio (solver asymptotic):
observed orders against the coupled solution, its limits (moving load, moving mass), the
per-order outputs, bad input and a study that keeps the per-order histories."""
import numpy as np
import pytest

import vbi
from vbi.groups import dimensionless_groups
from vbi.simulate import run
from vbi.solvers.asymptotic import orders
from vbi.study import compose_study, load_study, run_study
from vbi.system import build_system, plain

MOVING_MASS = ["vehicle=generic", "vehicle.mass=[[2000.0]]", "vehicle.damping=[[0.0]]", "vehicle.stiffness=[[0.0]]",
               "vehicle.contact_dofs=[0]", "vehicle.axle_offsets=[0.0]", "vehicle.body_dof=null",
               "vehicle.dof_names=[wheel]"]


def _quarter_car(solver: str, scale: float) -> dict:
    # the suspension scaled by `scale` at a fixed damping ratio: eps = Omega ~ sqrt(scale)
    k, m = 1.595e6 * scale, 5750.0 + 500.0
    return plain(vbi.compose(["vehicle=sprung_mass", "vehicle.wheel_mass=500", f"vehicle.stiffness={k}",
                              f"vehicle.damping={2 * 0.2 * np.sqrt(k * m)}", f"solver={solver}", "speed_kmh=100",
                              "solver.dt=0.0005"]))


def test_truncation_error_falls_like_eps_to_the_order_plus_one():
    # error of the expansion truncated at order k against the coupled solution, over eps = Omega
    # from 0.067 to 0.017 (measured: slopes 1.05, 1.89, 3.05 at order 0, 1, 2); at eps ~ 0.5 the
    # series is asymptotic, not convergent: order 2 is then worse than order 1 (8 % against 3 %)
    eps, errors = [], []
    for scale in (1 / 64, 1 / 256, 1 / 1024):
        _, hc = run(_quarter_car("coupled", scale))
        system = build_system(_quarter_car("asymptotic", scale))
        ref = hc.q @ system.bridge.w_out
        total = np.cumsum([z[0] @ system.bridge.w_out for z in orders(system, 2)], axis=0)
        errors.append(np.max(np.abs(total - ref), axis=1) / np.max(np.abs(ref)))
        eps.append(dimensionless_groups(system)["frequency_ratio"])
    slopes = np.polyfit(np.log(eps), np.log(np.array(errors)), 1)[0]
    np.testing.assert_allclose(slopes, [1.0, 2.0, 3.0], atol=0.15)
    assert np.all(errors[-1] < [2e-3, 1e-4, 2e-5])


def test_order_zero_is_the_moving_mass_and_for_light_wheels_the_moving_load(run):
    # no suspension (eps = 0): order 0 is exact, the coupled solution of a moving mass; the two
    # form the same operator in a different order, so they agree to the round-off accumulated
    # over the run's 2271 steps (measured 2e-12 of the peak)
    exact = run(*MOVING_MASS, "solver=coupled")
    zero = run(*MOVING_MASS, "solver=asymptotic", "solver.order=0")
    ref = exact.midspan_displacement.values
    np.testing.assert_allclose(zero.midspan_displacement.values, ref, rtol=0, atol=1e-11 * np.max(np.abs(ref)))
    # the thesis quarter car's 0.01 kg wheel: order 0 is the moving load (Eq. 3.64) to m_w / gm_b
    load = run("solver=moving_load")
    light = run("solver=asymptotic", "solver.order=0")
    ref = load.midspan_displacement.values
    np.testing.assert_allclose(light.midspan_displacement.values, ref, rtol=0, atol=1e-6 * np.max(np.abs(ref)))


def test_per_order_histories_sum_to_the_response_and_stop_at_the_order(run):
    for order in (0, 1, 2):
        ds = run("vehicle=rail_car_10dof", "speed_kmh=200", "solver=asymptotic", f"solver.order={order}")
        parts = ds.midspan_displacement_order.values
        assert ds.midspan_displacement_order.dims == ("time", "order") and ds.sizes["order"] == 3
        assert np.all(np.isfinite(parts[:, :order + 1])) and np.all(np.isnan(parts[:, order + 1:]))
        np.testing.assert_allclose(parts[:, :order + 1].sum(axis=1), ds.midspan_displacement.values, rtol=0,
                                   atol=1e-12 * float(ds.peak_midspan_displacement))
        peaks = ds.peak_midspan_displacement_order.values
        if order:           # the higher terms are corrections (the rail car: eps = 0.28)
            assert peaks[0] > 10 * np.max(peaks[1:order + 1])
    coupled = run("vehicle=rail_car_10dof", "speed_kmh=200", "solver=coupled")
    assert np.all(np.isnan(coupled.peak_midspan_displacement_order.values))
    # the rail car (eps = 0.28): the first two orders are within 2 % of the coupled peak
    first = run("vehicle=rail_car_10dof", "speed_kmh=200", "solver=asymptotic", "solver.order=1")
    assert float(first.peak_midspan_displacement) == pytest.approx(float(coupled.peak_midspan_displacement), rel=0.02)


@pytest.mark.parametrize("overrides, message", [
    (["solver.order=3"], "solver.order = 3: must be one of 0, 1, 2"),
    (["solver.order=true"], "solver.order = True: must be one of 0, 1, 2"),
    (["vehicle=rail_car_10dof", "vehicle.contact=hertz"], "supports only vehicle.contact = rigid"),
    (["acceleration=-0.5"], "assumes a constant speed"),
])
def test_bad_asymptotic_runs_are_refused(overrides, message):
    with pytest.raises(vbi.ConfigError, match=message):
        vbi.simulate(vbi.compose(["solver=asymptotic", *overrides]))


STUDY = """\
# @package _global_
defaults:
  - override /vehicle: rail_car_10dof
  - override /solver: asymptotic
study:
  design: grid
  factors:
    speed_kmh: {key: speed_kmh, levels: [150.0, 250.0]}
  outputs: [peak_midspan_displacement, frequency_ratio]
  histories: [midspan_displacement_order]
  history_dt: 0.01
"""


@pytest.mark.slow
def test_a_study_keeps_the_per_order_histories(studies, dask_cluster, tmp_path):
    spec = load_study(compose_study(studies("orders", STUDY), [f"study.scheduler={dask_cluster}",
                                                                "study.progress=false"]))
    ds = run_study(spec, tmp_path)
    h = ds.midspan_displacement_order
    assert h.dims == ("sample", "time", "order") and list(ds.order.values) == [0, 1, 2]
    ref = vbi.simulate(vbi.compose(["vehicle=rail_car_10dof", "solver=asymptotic", "speed_kmh=250"]))
    u = np.interp(ds.time.values, ref.time.values, ref.midspan_displacement_order.values[:, 1], right=np.nan)
    np.testing.assert_allclose(h.sel(sample=1, order=1).values, u, rtol=1e-12, atol=1e-18)
