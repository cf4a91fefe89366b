"""Damaged and foreign inputs of ``vbi-collect``: each is skipped with one message naming the
file and what is wrong, and no existing file is changed.

Results are real ``vbi.simulate`` runs of the moving force (milliseconds each once compiled);
multirun directories are built with the layout ``vbi-run -m`` leaves:
``<sweep>/<job>/result.nc`` and ``<sweep>/<job>/.hydra/overrides.yaml``.
"""
from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import vbi
from vbi.collect import main as collect_main

SPEEDS = (100.0, 200.0)


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> dict[float, bytes]:
    """The bytes of a real result.nc at each speed."""
    d = tmp_path_factory.mktemp("results")
    out = {}
    for v in SPEEDS:
        path = d / f"{v:g}.nc"
        vbi.simulate(vbi.compose(["vehicle=moving_force", f"speed_kmh={v:g}"])).to_netcdf(path, engine="h5netcdf")
        out[v] = path.read_bytes()
    return out


def _files(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _entries(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


def _foreign_netcdf4(path: Path) -> None:
    xr.Dataset({"x": ("t", [1.0])}).to_netcdf(path, engine="h5netcdf")


# ---------------------------------------------------------------------------- vbi-collect
def _job(sweep: Path, name: str, result: bytes | None, overrides: list[str] | None) -> Path:
    job = sweep / name
    job.mkdir(parents=True)
    if overrides is not None:
        (job / ".hydra").mkdir()
        (job / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in overrides))
    if result is not None:
        (job / "result.nc").write_bytes(result)
    return job


def _collect(capsys, *argv: str) -> tuple[str, str]:
    collect_main(list(argv))
    captured = capsys.readouterr()
    return captured.out, captured.err


def _load(path: Path) -> xr.Dataset:
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


def test_collect_skips_bad_jobs_and_names_them(results, tmp_path, capsys):
    sweep = tmp_path / "sweep"
    good = results[100.0]
    _job(sweep, "0", results[100.0], ["speed_kmh=100"])
    _job(sweep, "1", results[200.0], ["speed_kmh=200"])
    _job(sweep, "2", np.random.default_rng(2).bytes(3000), ["speed_kmh=300"])
    _job(sweep, "3", b"", ["speed_kmh=400"])
    _job(sweep, "4", good[:len(good) // 2], ["speed_kmh=500"])
    _foreign_netcdf4(_job(sweep, "5", None, ["speed_kmh=600"]) / "result.nc")
    out, err = _collect(capsys, str(sweep))
    assert out.startswith(f"vbi-collect: 2 runs -> {sweep / 'collected.nc'}")
    assert err.startswith("vbi-collect: warning: skipped 4 of 6 jobs:\n")
    for job, reason in [("2", "not a netCDF file"), ("3", "empty file (0 bytes)"),
                        ("4", "truncated netCDF file"), ("5", "not a vbi result")]:
        assert f"  {sweep / job / 'result.nc'}: {reason}" in err
    ds = _load(sweep / "collected.nc")
    np.testing.assert_array_equal(ds.speed_kmh.values, SPEEDS)
    assert list(ds.run_dir.values) == ["0", "1"]
    assert len(json.loads(ds.attrs["skipped"])) == 4 and json.loads(ds.attrs["label_notes"]) == []


def test_collect_with_no_good_job_exits_2_and_writes_nothing(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    _job(sweep, "0", b"", ["speed_kmh=100"])
    _job(sweep, "1", b"junk", ["speed_kmh=200"])
    (sweep / "collected.nc").write_bytes(b"an older collection")
    before = _files(tmp_path)
    with pytest.raises(SystemExit) as exc:
        collect_main([str(sweep)])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"vbi-collect: error: {sweep}: none of its 2 job results can be collected: ")
    assert f"{sweep / '0' / 'result.nc'}: empty file" in err and f"{sweep / '1' / 'result.nc'}: not a netCDF" in err
    assert _files(tmp_path) == before


def test_labels_come_from_the_recorded_config(results, tmp_path, capsys):
    sweep = tmp_path / "sweep"
    # a later vbi-run speed_kmh=-5 in job 0's directory failed, but rewrote its .hydra/
    _job(sweep, "0", results[100.0], ["vehicle=moving_force", "speed_kmh=-5"])
    _job(sweep, "1", results[200.0], ["vehicle=moving_force", "speed_kmh=200"])
    _job(sweep, "2", results[200.0], None)     # no .hydra/ at all
    out, err = _collect(capsys, str(sweep))
    ds = _load(sweep / "collected.nc")
    np.testing.assert_array_equal(ds.speed_kmh.values, [100.0, 200.0, 200.0])
    np.testing.assert_allclose(ds.speed.values * 3.6, ds.speed_kmh.values)
    assert list(ds.vehicle.values) == ["moving_force"] * 3
    assert list(ds.overrides.values) == ["vehicle=moving_force speed_kmh=100", "vehicle=moving_force speed_kmh=200",
                                         "vehicle=moving_force speed_kmh=200"]
    assert "2 of 3 jobs labelled from their result's recorded config" in err
    assert "  0: speed_kmh=-5 in .hydra/overrides.yaml, speed_kmh=100 in result.nc" in err
    assert "  2: no .hydra/overrides.yaml, labelled vehicle=moving_force speed_kmh=200" in err
    assert len(json.loads(ds.attrs["label_notes"])) == 2
    assert "speed_kmh=-5" not in out     # the printed table shows what was run


def test_group_choice_checked_against_the_recorded_config(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    for job, (claimed, run) in enumerate([("embs", "embs"), ("embs", "coupled")]):
        ds = vbi.simulate(vbi.compose(["vehicle=moving_force", f"solver={run}", "solver.dt=0.002"]))
        ds.to_netcdf(_job(sweep, str(job), None, [f"solver={claimed}", "solver.dt=0.002"]) / "result.nc",
                     engine="h5netcdf")
    _, err = _collect(capsys, str(sweep))
    ds = _load(sweep / "collected.nc")
    assert list(ds.solver.values) == ["embs", "coupled"]
    np.testing.assert_array_equal(ds.solver_dt.values, [0.002, 0.002])
    assert "  1: solver=embs in .hydra/overrides.yaml, solver=coupled in result.nc" in err
    assert "  0:" not in err


def test_collected_nc_is_replaced_atomically(results, tmp_path, capsys, monkeypatch):
    sweep = tmp_path / "sweep"
    _job(sweep, "0", results[100.0], ["speed_kmh=100"])
    out = sweep / "collected.nc"
    out.write_bytes(b"an older collection")

    def disk_full(self, path, *args, **kwargs):
        Path(path).write_bytes(b"half")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(xr.Dataset, "to_netcdf", disk_full)
    with pytest.raises(SystemExit) as exc:
        collect_main([str(sweep)])
    assert exc.value.code == 2
    assert capsys.readouterr().err == f"vbi-collect: error: {out}: cannot be written (No space left on device)\n"
    assert out.read_bytes() == b"an older collection"
    assert _entries(sweep) == ["0", "0/.hydra", "0/.hydra/overrides.yaml", "0/result.nc", "collected.nc"]
    monkeypatch.undo()

    _collect(capsys, str(sweep))
    assert _load(out).sizes == {"run": 1}
    assert not [p for p in sweep.iterdir() if p.name.endswith(".tmp")]


def test_collect_out_on_a_directory(results, tmp_path, capsys):
    sweep = tmp_path / "sweep"
    _job(sweep, "0", results[100.0], ["speed_kmh=100"])
    with pytest.raises(SystemExit) as exc:
        collect_main([str(sweep), "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert capsys.readouterr().err == (f"vbi-collect: error: {tmp_path}: is a directory; --out names the netCDF "
                                       "file to write\n")
