"""Track-irregularity realizations (``study.realizations``): the store layout, the statistics,
the sensitivity analysis on the chosen statistic, resume and repair, the report, and every
configuration error.

The study is the sprung mass on a class-4 PSD track, a Sobol design of 16 samples over speed and
suspension stiffness, run with 3 realizations and, as the reference, with 1.  Its speeds stay
below those of test_study's mesh-cache test, which counts the meshes the shared cluster's
workers build and needs meshes no earlier test has built.
"""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from test_study import _spec, _store_bytes

from vbi import ConfigError
from vbi.report import build_report
from vbi.study import compose_study, load_study, open_study, run_study
from vbi.study.batch import run_batch
from vbi.study.design import Factor
from vbi.study.integrity import FAULT_ENV
from vbi.study.layout import DONE, FAILED, MANIFEST, STORE
from vbi.study.realizations import STATISTICS, check_realizations, realization_config, seed_keys
from vbi.study.runner import SENSITIVITY, history_grid
from vbi.study.sensitivity import analyze
from vbi.study.spec import apply_values
from vbi.study.verify import verify_store

OUTPUTS = ["peak_midspan_displacement", "daf", "peak_body_acceleration"]
STUDY = """\
# @package _global_
defaults:
  - override /vehicle: sprung_mass
  - override /track: class4
study:
  design: sobol
  n: 4
  seed: 11
  batch_size: 4
  realizations: 3
  factors:
    speed_kmh: {key: speed_kmh, range: [80, 120]}
    stiffness: {key: vehicle.stiffness, scale: [0.5, 1.5]}
  outputs: [peak_midspan_displacement, daf, peak_body_acceleration]
  histories: [midspan_displacement]
  history_dt: 0.01
  report: false
"""
MORRIS = STUDY.replace("design: sobol", "design: morris").replace("n: 4", "n: 2") + \
    "  statistic: quantile\n  quantile: 0.9\n"


@pytest.fixture()
def rz(studies):
    """The study file's name (written where vbi-study looks for it)."""
    return studies("rz", STUDY)


@pytest.fixture(scope="module")
def runs(dask_cluster, tmp_path_factory):
    """The study with 3 realizations and with 1, run once for the module."""
    d = tmp_path_factory.mktemp("realizations")
    (d / "studies").mkdir()
    (d / "studies" / "rz.yaml").write_text(STUDY)
    mp = pytest.MonkeyPatch()
    mp.setenv("VBI_STUDY_PATH", str(d / "studies"))
    try:
        run_study(_spec("rz", scheduler=dask_cluster), d / "r3")
        run_study(_spec("rz", "study.realizations=1", scheduler=dask_cluster), d / "r1")
    finally:
        mp.undo()
    return d


# ------------------------------------------------------------------------------ the store
def test_outputs_carry_the_realization_dim(runs):
    ds = open_study(runs / "r3")
    assert set(ds.status.values) == {DONE} and ds.sizes["sample"] == 16
    assert ds.realization.values.tolist() == [0, 1, 2] and ds.statistic.values.tolist() == list(STATISTICS)
    for o in OUTPUTS:
        assert ds[o].dims == ("sample", "realization") and ds[f"{o}_stats"].dims == ("sample", "statistic")
        assert isinstance(ds[o].data, np.ndarray) and isinstance(ds[f"{o}_stats"].data, np.ndarray)   # loaded
        assert ds[f"{o}_stats"].attrs["units"] == ds[o].attrs["units"]
    for var in [*ds.data_vars.values(), *ds.coords.values()]:
        assert var.attrs.get("units") and var.attrs.get("long_name"), var.name
    assert ds.statistic.attrs["quantile"] == 0.95 and ds.statistic.attrs["std_ddof"] == 1
    assert (ds.attrs["realizations"], ds.attrs["statistic"], ds.attrs["quantile"]) == (3, "mean", 0.95)
    assert ds.midspan_displacement.dims == ("sample", "time")          # realization 0 only
    assert "realization 0" in ds.midspan_displacement.attrs["comment"]
    # the notebook idioms
    np.testing.assert_array_equal(ds.daf.mean("realization").values, ds.daf_stats.sel(statistic="mean").values)
    assert ds.daf_stats.sel(statistic="max").shape == (16,)


def test_statistics_are_numpys_on_the_stored_runs(runs):
    ds = open_study(runs / "r3")
    for o in OUTPUTS:
        y, st = ds[o].values, ds[f"{o}_stats"]
        np.testing.assert_array_equal(st.sel(statistic="mean").values, np.mean(y, axis=1))
        np.testing.assert_array_equal(st.sel(statistic="std").values, np.std(y, axis=1, ddof=1))
        np.testing.assert_array_equal(st.sel(statistic="min").values, np.min(y, axis=1))
        np.testing.assert_array_equal(st.sel(statistic="quantile").values, np.quantile(y, 0.95, axis=1))
        np.testing.assert_array_equal(st.sel(statistic="max").values, np.max(y, axis=1))


def test_realization_zero_is_the_study_without_realizations(runs):
    r3, r1 = open_study(runs / "r3"), open_study(runs / "r1")
    for o in OUTPUTS:
        np.testing.assert_array_equal(r3[o].sel(realization=0).values, r1[o].values)
        # the realizations differ: every sample, every realization from every other
        y = r3[o].values
        assert np.all(y[:, 0] != y[:, 1]) and np.all(y[:, 1] != y[:, 2]) and np.all(y[:, 0] != y[:, 2])
    np.testing.assert_array_equal(r3.midspan_displacement.values, r1.midspan_displacement.values)
    np.testing.assert_array_equal(r3.speed_kmh.values, r1.speed_kmh.values)


def test_one_realization_keeps_the_store_of_before(runs):
    r1 = open_study(runs / "r1")
    assert "realization" not in r1.dims and "statistic" not in r1.dims
    assert not [v for v in r1.data_vars if v.endswith("_stats")] and "realizations" not in r1.attrs
    assert "realizations" not in json.loads(r1.attrs["study_config"])
    assert "statistic" not in xr.load_dataset(runs / "r1" / SENSITIVITY).attrs


def test_realizations_enter_the_fingerprint_only_when_set(rz):
    plain = load_study(compose_study(rz, ["study.realizations=1"]))
    assert not {"realizations", "statistic", "quantile"} & set(plain.identity())
    again = load_study(compose_study(rz, ["study.realizations=1", "study.statistic=mean", "study.quantile=0.95"]))
    assert again.fingerprint == plain.fingerprint
    r3 = load_study(compose_study(rz))
    assert (r3.identity()["realizations"], r3.identity()["statistic"]) == (3, "mean")
    fingerprints = {plain.fingerprint, r3.fingerprint,
                    load_study(compose_study(rz, ["study.statistic=max"])).fingerprint,
                    load_study(compose_study(rz, ["study.statistic=quantile", "study.quantile=0.9"])).fingerprint}
    assert len(fingerprints) == 4


# ----------------------------------------------------------------------------- sensitivity
def test_sobol_indices_are_of_the_mean_over_realizations(runs):
    ds = open_study(runs / "r3")
    sens = xr.load_dataset(runs / "r3" / SENSITIVITY)
    assert (sens.attrs["statistic"], sens.attrs["realizations"]) == ("mean", 3)
    assert "mean over the 3 track realizations" in sens.attrs["statistic_note"]
    factors = _factors(ds)
    X = ds.design_matrix.values
    ref = analyze("sobol", factors, X, {o: np.mean(ds[o].values, axis=1) for o in OUTPUTS}, seed=11)
    for key in ("S1", "ST", "S1_conf", "ST_conf"):
        np.testing.assert_array_equal(sens[key].values, ref[key].values)
    raw = analyze("sobol", factors, X, {o: ds[o].values[:, 0] for o in OUTPUTS}, seed=11)
    assert not np.allclose(sens.S1.values, raw.S1.values)       # not the indices of realization 0


@pytest.mark.slow
def test_morris_indices_of_a_quantile(studies, dask_cluster, tmp_path):
    name = studies("rz_morris", MORRIS)
    run_study(_spec(name, scheduler=dask_cluster), tmp_path)
    ds = open_study(tmp_path)
    sens = xr.load_dataset(tmp_path / SENSITIVITY)
    assert (sens.attrs["statistic"], sens.attrs["quantile"]) == ("quantile", 0.9)
    np.testing.assert_array_equal(ds.daf_stats.sel(statistic="quantile").values,
                                  np.quantile(ds.daf.values, 0.9, axis=1))
    ref = analyze("morris", _factors(ds), ds.design_matrix.values,
                  {o: np.quantile(ds[o].values, 0.9, axis=1) for o in OUTPUTS}, seed=11)
    np.testing.assert_array_equal(sens.mu_star.values, ref.mu_star.values)
    build_report(tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "The indices are computed on the 0.9 quantile (linear interpolation) over the 3 track realizations" in md


def _factors(ds) -> list[Factor]:
    ident = json.loads(ds.attrs["study_config"])
    return [Factor(**{**f, "levels": tuple(f["levels"])}) for f in ident["factors"]]


# ------------------------------------------------------------------------- resume, repair
def test_damaged_realization_chunks_are_recomputed_exactly(runs, rz, dask_cluster, tmp_path):
    """The batch records cover the realization outputs and their statistics; a rerun repairs."""
    run = Path(shutil.copytree(runs / "r3", tmp_path / "run"))
    store = run / STORE
    rec = json.loads((store / MANIFEST / "4.json").read_text())
    assert {f"{o}/1.0" for o in OUTPUTS} | {f"{o}_stats/1.0" for o in OUTPUTS} <= set(rec["files"])
    data = (store / "daf_stats" / "1.0").read_bytes()
    (store / "daf_stats" / "1.0").write_bytes(data[:len(data) // 2])
    (store / "peak_body_acceleration" / "3.0").unlink()
    rep = verify_store(store)
    assert sorted(rep.damaged) == [4, 12]
    assert "truncated" in rep.damaged[4]["daf_stats/1.0"] and rep.damaged[12] == {"peak_body_acceleration/3.0":
                                                                                    "missing"}
    with pytest.warns(UserWarning, match="read as pending"):
        ds = open_study(run)
    assert np.isnan(ds.daf.values[4:8]).all() and np.isnan(ds.daf_stats.values[4:8]).all()
    run_study(_spec(rz, scheduler=dask_cluster), run)
    assert _store_bytes(store) == _store_bytes(runs / "r3" / STORE)
    xr.testing.assert_identical(xr.load_dataset(run / SENSITIVITY), xr.load_dataset(runs / "r3" / SENSITIVITY))


def test_resume_after_an_interrupted_study(runs, rz, dask_cluster, monkeypatch, tmp_path):
    """Creation stopped halfway (the fault hook), then a batch written without its record (a kill
    mid-batch): each time the same study again, and the store is the uninterrupted run's."""
    run = tmp_path / "run"
    monkeypatch.setenv(FAULT_ENV, "template")
    with pytest.raises(RuntimeError, match="stopped after"):
        run_study(_spec(rz, scheduler=dask_cluster), run)
    monkeypatch.delenv(FAULT_ENV)
    assert verify_store(run / STORE).state == "incomplete"
    run_study(_spec(rz, scheduler=dask_cluster), run)
    assert _store_bytes(run / STORE) == _store_bytes(runs / "r3" / STORE)
    (run / STORE / MANIFEST / "8.json").unlink()
    assert verify_store(run / STORE).unrecorded == (8,)
    ds = run_study(_spec(rz, scheduler=dask_cluster), run)
    assert set(ds.status.values) == {DONE}
    assert _store_bytes(run / STORE) == _store_bytes(runs / "r3" / STORE)


def test_a_failing_realization_fails_its_sample(rz, monkeypatch):
    """One realization's error fails the whole sample (named with its seed); the other samples
    of the batch are done."""
    import importlib

    simulate = importlib.import_module("vbi.simulate")     # the module (vbi.simulate is also a function)
    spec = load_study(compose_study(rz, ["study.progress=false"]))
    real = simulate.run

    def run(cfg):
        if cfg["track"]["seed"] == 3 and cfg["speed_kmh"] > 100:
            raise ValueError("a failure")
        return real(cfg)

    monkeypatch.setattr(simulate, "run", run)
    X = np.array([[90.0, 1.0], [110.0, 1.0]])
    res = run_batch(spec, 0, X, history_grid(spec, X), None, False)
    assert res["status"].tolist() == [DONE, FAILED]
    assert res["error"][1] == "realization 2 (track.seed = 3): ValueError: a failure"
    for o in OUTPUTS:
        assert np.isfinite(res["arrays"][o][0]).all() and np.isnan(res["arrays"][o][1]).all()
        assert np.isnan(res["arrays"][f"{o}_stats"][1]).all()


# ---------------------------------------------------------------------------------- seeds
def test_seeds_are_offset_after_the_factor_values(rz):
    spec = load_study(compose_study(rz))
    track = Factor("track", "track", levels=("class5", "smooth"))
    cfg = apply_values(spec.base, {track: "class5"})
    assert [realization_config(cfg, r)["track"]["seed"] for r in range(3)] == [1, 2, 3]
    assert cfg["track"]["seed"] == 1                               # the sample's config is not changed
    smooth = apply_values(spec.base, {track: "smooth"})
    assert realization_config(smooth, 2)["track"] == smooth["track"]


def test_added_profiles_are_offset_too():
    cfg = {"track": {"type": "psd", "seed": 4, "add": [{"type": "psd", "seed": 10}, {"type": "bump"},
                                                        {"type": "psd", "seed": 0}]}}
    assert seed_keys(cfg) == ["track.seed", "track.add[0].seed", "track.add[2].seed"]
    out = realization_config(cfg, 2)
    assert (out["track"]["seed"], out["track"]["add"][0]["seed"], out["track"]["add"][2]["seed"]) == (6, 12, 2)
    assert "seed" not in out["track"]["add"][1] and cfg["track"]["add"][0]["seed"] == 10
    # a smooth base track with a seeded added profile has realizations
    base = {"track": {"type": "smooth", "add": [{"type": "psd", "seed": 1}]}}
    assert check_realizations({"realizations": 2}, base, [], "vbi") == (2, "mean", 0.95)


# ---------------------------------------------------------------------------------- errors
@pytest.mark.parametrize("overrides,message", [
    (["study.realizations=0"], r"study.realizations = 0: must be an integer >= 1"),
    (["study.realizations=-2"], r"study.realizations = -2: must be an integer >= 1"),
    (["study.realizations=2.5"], r"study.realizations: .*2.5.*could not be converted to Integer"),
    (["track=smooth"], r"study.realizations = 3: the track \(type smooth\) has no random seed, realizations "
                       r"would be identical"),
    (["study.statistic=median"], r"study.statistic = 'median': must be one of mean, std, min, quantile, max"),
    (["study.statistic=quantile", "study.quantile=1.0"], r"study.quantile = 1.0: must be a number with 0 < q < 1"),
    (["study.quantile=0"], r"study.quantile = 0.0: must be a number with 0 < q < 1"),
    (["study.realizations=400", "study.max_store_gb=1e-4"],
     r"16 samples \(400 realizations each\) x .* more than study.max_store_gb = 0.0001: lower study.n, "
     r"study.realizations"),
])
def test_bad_realization_settings_name_the_key(rz, overrides, message):
    with pytest.raises(ConfigError, match=message):
        load_study(compose_study(rz, overrides))


def test_store_budget_counts_the_realizations(rz):
    assert load_study(compose_study(rz, ["study.realizations=1", "study.max_store_gb=1e-4"])).realizations == 1


def _with_factor(studies, line: str) -> str:
    """The study with one more factor (a study file: Hydra cannot add a typed factor by override)."""
    return studies("rz_more", STUDY.replace("  outputs:", f"    {line}\n  outputs:"))


def test_a_factor_on_a_track_seed_clashes(studies):
    name = _with_factor(studies, "phase: {key: track.seed, levels: [1, 2]}")
    with pytest.raises(ConfigError, match=r"study.factors.phase.key: 'track.seed' is a track seed, and "
                                          r"study.realizations = 3 sets the seeds .* would clash"):
        load_study(compose_study(name))
    assert load_study(compose_study(name, ["study.realizations=1"])).realizations == 1


def test_a_seeded_track_preset_factor_makes_a_smooth_base_random(studies):
    name = _with_factor(studies, "track: {key: track, levels: [smooth, class5]}")
    assert load_study(compose_study(name, ["track=smooth"])).realizations == 3
    name = _with_factor(studies, "track: {key: track, levels: [smooth]}")
    with pytest.raises(ConfigError, match=r"the track \(type smooth\) has no random seed"):
        load_study(compose_study(name, ["track=smooth"]))


def test_python_models_have_no_realizations(studies):
    from test_study import ISHIGAMI_STUDY

    name = studies("ishigami", ISHIGAMI_STUDY.format(n=8))
    with pytest.raises(ConfigError, match=r"study.realizations = 2: realizations vary the seeds of the run's "
                                          r"track, and study.model = 'python:study_models:ishigami' has none"):
        load_study(compose_study(name, ["study.realizations=2", "study.allow_python_model=true"]))


def test_cli_refuses_before_writing(rz, cli, tmp_path):
    from vbi.cli import study

    code, out, err = cli(study, f"study={rz}", "track=smooth", f"hydra.run.dir={tmp_path / 'run'}")
    assert code == 2 and "has no random seed, realizations would be identical" in err
    assert not (tmp_path / "run").exists()


# ---------------------------------------------------------------------------------- report
@pytest.mark.slow
def test_report_shows_the_spread(runs, tmp_path):
    build_report(runs / "r3", tmp_path)
    md = (tmp_path / "report.md").read_text()
    assert "## Spread over track realizations" in md and "median CV" in md
    assert "The indices are computed on the mean over the 3 track realizations of each sample" in md
    assert "Histories are of realization 0" in md
    assert (tmp_path / "figures" / "realization_spread.png").stat().st_size > 5000
    ds = open_study(runs / "r3")
    st = ds.daf_stats
    cv = np.median(st.sel(statistic="std").values / np.abs(st.sel(statistic="mean").values))
    assert f"| `daf` | {cv:.3g} |" in md
    # the checks count every run
    assert "/ 48 (" in md


def test_realizations_offset_the_seeds_of_added_profiles():
    # a bump plus a PSD profile (track.add): each realization is another sample of the PSD part
    from vbi import compose, simulate
    from vbi.system import plain

    cfg = plain(compose(["vehicle=rail_car_10dof", "track=bump", "track.add=[{type: psd, family: german, "
                         "irregularity_class: high, seed: 5}]"]))
    assert seed_keys(cfg) == ["track.add[0].seed"]
    runs = [simulate(realization_config(cfg, r)) for r in range(3)]
    assert [realization_config(cfg, r)["track"]["add"][0]["seed"] for r in range(3)] == [5, 6, 7]
    assert cfg["track"]["add"][0]["seed"] == 5                     # the sample's own config is untouched
    peaks = [float(ds.peak_midspan_acceleration) for ds in runs]
    assert len(set(peaks)) == 3
    # the bump is in every realization: at its centre the profile is the PSD part raised by 10 mm
    from vbi.track import build_profile

    for r in range(3):
        rc = realization_config(cfg, r)
        whole = build_profile(rc).evaluate(np.array([12.5]))[0]
        psd_only = build_profile({"track": rc["track"]["add"][0]}).evaluate(np.array([12.5]))[0]
        assert whole - psd_only == pytest.approx([-0.01], abs=1e-15)
        assert float(runs[r].irregularity_rms) == pytest.approx(float(runs[0].irregularity_rms), rel=1e-12)
