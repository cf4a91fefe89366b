"""Reliability of study runs around the store: input files checked by content on resume,
temporaries of killed runs, read-only run dirs, full disks, dying Dask workers and the
``vbi-collect`` inputs and outputs it refuses."""
import errno
import hashlib
import json
import logging
import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from conftest import TESTS_DIR
from test_study import _spec, _store_bytes

from vbi import ConfigError
from vbi.cli import report as report_entry
from vbi.cli import run as run_entry
from vbi.cli import study as study_entry
from vbi.collect import main as collect_main
from vbi.rundir import LOCK, clean_temporaries, exclusive
from vbi.study import compose_study, load_study, run_study
from vbi.study.design import Factor
from vbi.study.design import sample as design_sample
from vbi.study.inputs import input_files
from vbi.study.integrity import TEMPLATE_RECORD
from vbi.study.layout import DONE, MANIFEST, STORE, factor_columns
from vbi.study.runner import SENSITIVITY, WorkersLost
from vbi.study.verify import verify_store

PROFILE = Path(__file__).resolve().parents[1] / "vbi" / "track" / "data" / "example_profile.csv"
CSV_GRID = """\
# @package _global_
defaults:
  - override /vehicle: sprung_mass
  - override /track: csv
track:
  file: {profile}
study:
  design: grid
  factors:
    speed_kmh: {{key: speed_kmh, levels: [100.0, 140.0, 180.0, 220.0]}}
  outputs: [daf, peak_body_acceleration]
  batch_size: 1
"""
ISHIGAMI = """\
# @package _global_
study:
  design: sobol
  n: 8
  seed: 3
  model: python:{module}
  outputs: [y]
  batch_size: 8
  factors:
    x1: {{key: x1, range: [-3.141592653589793, 3.141592653589793]}}
    x2: {{key: x2, range: [-3.141592653589793, 3.141592653589793]}}
    x3: {{key: x3, range: [-3.141592653589793, 3.141592653589793]}}
"""
SMALL = """\
# @package _global_
defaults:
  - override /vehicle: sprung_mass
study:
  design: grid
  factors:
    speed_kmh: {key: speed_kmh, levels: [100.0, 150.0]}
  outputs: [daf]
  progress: false
  report: false
"""
PYTHON = "study.allow_python_model=true"
DIE_FLAG = "VBI_TEST_DIE_FLAG"


def dying_ishigami(values: dict) -> dict:
    """The Ishigami function, killing its own worker process for x3 > 2.5 while the file named by
    $VBI_TEST_DIE_FLAG exists (a worker lost with its task)."""
    from study_models import ishigami

    flag = os.environ.get(DIE_FLAG, "")
    if values["x3"] > 2.5 and flag and os.path.exists(flag):
        os.kill(os.getpid(), signal.SIGKILL)
    return ishigami(values)


def _scale_profile(path: Path, factor: float) -> None:
    """Multiply the profile column of a profile CSV (keeping its comments and header)."""
    lines = path.read_text().splitlines()
    head = lines.index("x,r")
    rows = [f"{x},{float(r) * factor:.6f}" for x, r in (line.split(",") for line in lines[head + 1:])]
    path.write_text("\n".join([*lines[:head + 1], *rows]) + "\n")


def _ishigami(studies, module="study_models:ishigami"):
    return studies("ishigami_rel", ISHIGAMI.format(module=module))


# ------------------------------------------------------------------------- input files
@pytest.mark.slow
def test_input_files_are_found_by_key_and_level(studies, tmp_path):
    """Every key that names a file, in the base run and in a factor's levels (a path or a preset)."""
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    shutil.copy(PROFILE, a)
    shutil.copy(PROFILE, b)
    _scale_profile(b, 2.0)
    name = studies("small_inputs", SMALL)
    spec = load_study(compose_study(name, ["track=csv", f"track.file={a}"]))
    speed = Factor("speed_kmh", "speed_kmh", levels=(100.0, 150.0))
    profile = Factor("profile", "track.file", levels=(str(a), str(b)))
    track = Factor("track_preset", "track", levels=("smooth", "csv"))
    assert spec.inputs == input_files(spec.base, spec.factors)
    found = input_files(spec.base, [speed, profile, track])
    sha = {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in (a, b, PROFILE)}
    assert {k: (Path(v["path"]), v["sha256"]) for k, v in found.items()} == {
        "track.file": (a, sha[a]),
        f"track.file at study.factors.profile = {b}": (b, sha[b]),
        "track.file at study.factors.track_preset = csv": (PROFILE, sha[PROFILE]),
    }
    axles = tmp_path / "axles.csv"
    axles.write_text("position,load\n0,100000\n3,100000\n")
    veh = load_study(compose_study(name, ["vehicle=axle_loads", f"vehicle.file={axles}", "vehicle.positions=null",
                                          "vehicle.loads=null"]))
    assert veh.inputs["vehicle.file"]["sha256"] == hashlib.sha256(axles.read_bytes()).hexdigest()
    imported = load_study(compose_study(name, ["bridge=imported_example"]))
    assert sorted(imported.inputs) == ["bridge.deck", "bridge.mass_matrix", "bridge.stiffness_matrix"]
    # a study without input files: no inputs in its identity, so its fingerprint is the one it had
    plain = load_study(compose_study(name))
    assert plain.inputs == {} and "inputs" not in plain.identity()
    assert "inputs" in imported.identity() and imported.identity()["inputs"]["bridge.deck"] == \
        imported.inputs["bridge.deck"]["sha256"]


@pytest.mark.slow
def test_a_changed_input_file_refuses_the_resume(studies, dask_cluster, tmp_path, cli, capsys):
    """Killed after 3 batches, the profile edited, the same command again: refused, naming the
    file; ``study.restart=true`` discards the store and computes it from the new profile."""
    profile = tmp_path / "profile.csv"
    shutil.copy(PROFILE, profile)
    name = studies("csv_grid", CSV_GRID.format(profile=profile))
    run = tmp_path / "run"
    spec = _spec(name, scheduler=dask_cluster)
    assert spec.inputs["track.file"]["sha256"] == hashlib.sha256(profile.read_bytes()).hexdigest()
    old = run_study(spec, run).daf.values
    store = run / STORE
    for key in ["daf/3", "peak_body_acceleration/3", "status/3", f"{MANIFEST}/3.json"]:
        (store / key).unlink()            # as a kill after the third batch leaves it
    assert verify_store(store, spec).state == "checked"
    _scale_profile(profile, 3.0)
    before = _store_bytes(store)
    edited = _spec(name, scheduler=dask_cluster)
    rep = verify_store(store, edited)
    assert rep.state == "other" and not rep.ok
    assert f"track.file = {profile} changed since this store was written (sha256 " \
           f"{spec.inputs['track.file']['sha256'][:12]}" in rep.message
    assert "study.restart=true" in rep.message
    with pytest.raises(ConfigError, match=r"track.file = .*profile.csv changed since this store was written"):
        run_study(edited, run)
    assert _store_bytes(store) == before
    cmd = [f"study={name}", f"study.scheduler={dask_cluster}", "study.report=false", "study.progress=false",
           f"hydra.run.dir={run}"]
    capsys.readouterr()      # the log of the runs above, through the handlers an earlier command set up
    code, out, err = cli(study_entry, *cmd)
    assert code == 2 and "profile.csv changed since this store was written" in err and "Traceback" not in err
    assert _store_bytes(store) == before
    # a fresh run on the edited profile, and the restart: the same store
    fresh = run_study(edited, tmp_path / "fresh").daf.values
    capsys.readouterr()
    code, out, err = cli(study_entry, *cmd, "study.restart=true")
    assert code == 0, err
    assert _store_bytes(store) == _store_bytes(tmp_path / "fresh" / STORE)
    assert not np.allclose(fresh, old, rtol=1e-3)           # the profile matters: 3x the irregularities
    assert not [p for p in run.iterdir() if p.name.endswith(".tmp")]


# ------------------------------------------------------------------------- temporaries
def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_temporaries_of_killed_runs_are_removed_by_the_next_run(studies, dask_cluster, tmp_path):
    run = tmp_path / "run"
    spec = _spec(_ishigami(studies), PYTHON, scheduler=dask_cluster)
    run_study(spec, run)
    # a study without input files keeps the store bytes it had: no record of them anywhere
    record = json.loads((run / STORE / TEMPLATE_RECORD).read_text())
    attrs = json.loads((run / STORE / ".zattrs").read_text())
    assert "inputs" not in record and "input_files" not in attrs and "inputs" not in attrs["study_config"]
    before = _store_bytes(run / STORE)
    dead = _dead_pid()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        planted = [run / f".sensitivity.nc.{dead}-0badf00d.tmp", run / f".result.nc.{live.pid}-0badf00d.tmp",
                   run / "figures" / f".report.html.{dead}.0badf00d.tmp",
                   run / STORE / MANIFEST / f".8.json.{dead}-0badf00d.tmp", run / STORE / "y" / "1.0badf00d.partial"]
        for p in planted:
            p.parent.mkdir(exist_ok=True)
            p.write_bytes(b"left by a kill")
        hydra_tmp = run / f".hydra.{dead}-0badf00d.tmp"
        hydra_tmp.mkdir()
        (hydra_tmp / "config.yaml").write_text("{}")
        others = {run / "sensitivity.nc.tmp": b"not vbi's", run / "notes.1234.tmp": b"not vbi's either"}
        for p, data in others.items():
            p.write_bytes(data)
        # without the lock only those of dead processes go
        assert set(clean_temporaries(run, held=False)) == {planted[0], planted[2], hydra_tmp}
        assert planted[1].exists()
        (run / SENSITIVITY).unlink()
        run_study(spec, run)            # the same command: holds the lock, removes the rest
    finally:
        live.kill()
        live.wait()
    assert not any(p.exists() for p in planted) and not hydra_tmp.exists()
    assert {p: p.read_bytes() for p in others} == others
    assert _store_bytes(run / STORE) == before and (run / SENSITIVITY).exists()
    assert not (run / LOCK).exists()


# ------------------------------------------------------------------------- read-only run dirs
def _lock_read_only(monkeypatch) -> None:
    """Run dirs whose lock file cannot be created, as on a read-only file system (root writes
    anywhere: chmod cannot make a run dir read-only for the test suite)."""
    real = os.open

    def fake(path, flags, *args, **kwargs):
        if str(path).endswith(LOCK) and flags & os.O_CREAT:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
        return real(path, flags, *args, **kwargs)
    monkeypatch.setattr(os, "open", fake)


@pytest.mark.slow
def test_a_read_only_study_is_verified_and_reported_elsewhere(studies, dask_cluster, tmp_path, cli, monkeypatch):
    name = studies("small_ro", SMALL)
    d = tmp_path / "run"
    sched = f"study.scheduler={dask_cluster}"
    code, out, err = cli(study_entry, f"study={name}", sched, f"hydra.run.dir={d}")
    assert code == 0, err
    before = _store_bytes(d / STORE)
    _lock_read_only(monkeypatch)
    code, out, err = cli(study_entry, f"study={name}", sched, "study.verify=true", f"hydra.run.dir={d}")
    assert code == 0, err
    assert "verified" in out and "2/2 samples done" in out and not (d / LOCK).exists()
    code, out, err = cli(study_entry, f"study={name}", sched, f"hydra.run.dir={d}")
    assert code == 2 and "Traceback" not in err
    assert err.strip().startswith(f"vbi-study: error: {d.resolve()}: cannot be written (creating its lock file "
                                  f"{LOCK}: Read-only file system)")
    code, out, err = cli(run_entry, "vehicle=moving_force", f"hydra.run.dir={d}")
    assert code == 2 and "Traceback" not in err and "cannot be written (creating its lock file" in err
    assert not (d / "result.nc").exists()
    code, out, err = cli(report_entry, str(d))
    assert code == 2 and "give --out DIR to write the report elsewhere" in err and "Traceback" not in err
    assert not (d / "report.html").exists()
    code, out, err = cli(report_entry, str(d), "--out", str(tmp_path / "elsewhere"))
    assert code == 0, err
    assert (tmp_path / "elsewhere" / "report.html").is_file() and not (d / "report.html").exists()
    assert _store_bytes(d / STORE) == before


# ----------------------------------------------------------------------------- full disks
def _enospc(path="x"):
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))


@pytest.mark.slow
def test_a_full_disk_while_writing_batches_keeps_the_finished_ones(studies, dask_cluster, tmp_path, monkeypatch,
                                                                   caplog):
    import vbi.study.runner as runner

    name = _ishigami(studies)
    spec = _spec(name, PYTHON, "study.write_from=client", scheduler=dask_cluster)
    run_study(spec, tmp_path / "ref")
    real, calls = runner.write_region, []

    def full_after_two(path, start, *args):
        calls.append(start)
        if len(calls) > 2:
            raise _enospc(Path(path) / "y" / str(start // 8))
        real(path, start, *args)
    monkeypatch.setattr(runner, "write_region", full_after_two)
    with pytest.raises(ConfigError, match=r"study.zarr: No space left on device while writing a batch \(.*\): "
                                          r"2 batches finished before are kept; the same command resumes"):
        run_study(spec, tmp_path / "run")
    monkeypatch.setattr(runner, "write_region", real)
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="vbi.study"):
        run_study(spec, tmp_path / "run")
    assert "16 of 40 samples done" in caplog.text
    assert _store_bytes(tmp_path / "run" / STORE) == _store_bytes(tmp_path / "ref" / STORE)


@pytest.mark.slow
def test_a_full_disk_while_writing_the_template(studies, dask_cluster, tmp_path, monkeypatch, cli, capsys):
    name = _ishigami(studies)
    spec = _spec(name, PYTHON, scheduler=dask_cluster)
    run_study(spec, tmp_path / "ref")
    capsys.readouterr()      # the log of that run, through the handlers an earlier command set up
    real, n = Path.write_bytes, []

    def full(self, data):
        if STORE in str(self):
            n.append(self)
            if len(n) > 10:
                raise _enospc(self)
        return real(self, data)
    monkeypatch.setattr(Path, "write_bytes", full)
    d = tmp_path / "run"
    code, out, err = cli(study_entry, f"study={name}", PYTHON, f"study.scheduler={dask_cluster}",
                         "study.report=false", f"hydra.run.dir={d}")
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "study.zarr: No space left on device while creating the store's template" in err
    assert "nothing was computed yet; the same command rebuilds the template" in err
    monkeypatch.setattr(Path, "write_bytes", real)
    run_study(spec, d)
    assert _store_bytes(d / STORE) == _store_bytes(tmp_path / "ref" / STORE)


def test_vbi_run_on_a_full_disk_says_so_and_leaves_no_lock(cli, tmp_path, monkeypatch):
    d = tmp_path / "run"
    d.mkdir()
    # an earlier run's file keeps the run dir (and the place of the log Hydra's handler still names)
    (d / "notes.txt").write_text("kept\n")
    monkeypatch.setattr(os, "pwrite", lambda *a: (_ for _ in ()).throw(_enospc(d / LOCK)))
    code, out, err = cli(run_entry, "vehicle=moving_force", f"hydra.run.dir={d}")
    assert code == 2 and "Traceback" not in err
    assert f"cannot write its lock file {LOCK} (No space left on device)" in err
    assert not (d / LOCK).exists()
    monkeypatch.undo()
    monkeypatch.setattr(xr.Dataset, "to_netcdf", lambda self, path, **k: (_ for _ in ()).throw(_enospc(path)))
    code, out, err = cli(run_entry, "vehicle=moving_force", f"hydra.run.dir={d}")
    assert code == 2 and "Traceback" not in err and "No space left on device while vbi-run was writing" in err
    assert sorted(p.name for p in d.iterdir()) == ["notes.txt"]     # no lock, result, temporary or log


def test_exclusive_refuses_an_unwritable_run_dir_unless_read_only(tmp_path, monkeypatch):
    _lock_read_only(monkeypatch)
    with pytest.raises(ConfigError, match=r"cannot be written \(creating its lock file .vbi.lock: Read-only file "
                                          r"system\); choose another run dir"):
        with exclusive(tmp_path, "vbi-run"):
            pass
    with exclusive(tmp_path, "check", read_only=True) as d:
        assert d == tmp_path.resolve()
    assert not (tmp_path / LOCK).exists()


# ------------------------------------------------------------------------- dying workers
@pytest.mark.slow
def test_workers_that_die_twice_stop_the_study_with_a_message(studies, tmp_path, monkeypatch, caplog):
    """Both workers of a LocalCluster killed by their task (once, then again on the retry): a
    WorkersLost error (a ConfigError, exit 2 in the CLI) saying that the finished batches are
    kept; the same command then resumes."""
    import dask
    import distributed  # noqa: F401 - its config defaults first: leaving dask.config.set would drop them

    flag = tmp_path / "die.flag"
    flag.touch()
    monkeypatch.setenv(DIE_FLAG, str(flag))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS_DIR), os.environ.get("PYTHONPATH", "")]))
    name = _ishigami(studies, "test_store_reliability:dying_ishigami")
    spec = _spec(name, PYTHON, "study.workers=2", "study.sensitivity=false")
    X = design_sample(spec.design, list(spec.factors), spec.n, spec.seed)
    x3 = factor_columns(spec, X)["x3"]
    dying = [s for s in range(0, 40, 8) if np.any(x3[s:s + 8] > 2.5)]
    assert 0 < len(dying) < 5
    # a task lost at its worker's first death; the workers dying together also lose the scattered
    # study, and with it the tasks queued on the others (FutureCancelledError)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with caplog.at_level(logging.WARNING, logger="vbi.study"):
            with pytest.raises(WorkersLost) as exc:
                run_study(spec, tmp_path / "run")
    m = re.fullmatch(r".*study.zarr: the Dask workers died while running (\d) batches \((KilledWorker|"
                     r"FutureCancelledError): .*\); the (\d) batches finished before are kept: run the same "
                     r"command again to resume", str(exc.value), flags=re.S)
    assert m, str(exc.value)
    lost, kept = int(m.group(1)), int(m.group(3))
    # a finished batch can be lost too: its result, not yet gathered, died with its worker
    assert len(dying) <= lost <= 5 and kept <= 5 - len(dying)
    assert kept == len(list((tmp_path / "run" / STORE / MANIFEST).glob("*[0-9].json")))
    assert re.search(r"the Dask workers of \d batches died \(.*\); submitting them once more", caplog.text)
    assert isinstance(exc.value, ConfigError)      # the CLI's one message and exit status 2
    flag.unlink()
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="vbi.study"):
        ds = run_study(spec, tmp_path / "run")
    assert f"resuming {tmp_path / 'run' / STORE}: {8 * kept} of 40 samples done" in caplog.text
    assert set(ds.status.values) == {DONE}


# ------------------------------------------------------------------------------ vbi-collect
def _result(job_dir: Path, hydra: bool = True) -> None:
    """A minimal result.nc with vbi-run's layout."""
    t = np.arange(11) * 0.1
    ds = xr.Dataset({"midspan_displacement": ("time", np.sin(t), {"units": "m", "long_name": "displacement"}),
                     "peak_midspan_displacement": ((), 0.84, {"units": "m", "long_name": "peak"})},
                    coords={"time": ("time", t, {"units": "s", "long_name": "time"})},
                    attrs={"config": json.dumps({"speed_kmh": 100.0})})
    job_dir.mkdir(parents=True)
    if hydra:
        (job_dir / ".hydra").mkdir()
        (job_dir / ".hydra" / "overrides.yaml").write_text("- speed_kmh=100\n")
    ds.to_netcdf(job_dir / "result.nc", engine="h5netcdf")


def test_vbi_collect_refuses_to_overwrite_what_it_did_not_write(tmp_path, capsys):
    _result(tmp_path / "sweep" / "0")
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes\n")
    with pytest.raises(SystemExit) as exc:
        collect_main([str(tmp_path / "sweep"), "--out", str(notes)])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "exists and is not a netCDF file that vbi-collect wrote" in err
    assert notes.read_text() == "my notes\n"
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", [1.0])}).to_netcdf(foreign, engine="h5netcdf")
    data = foreign.read_bytes()
    with pytest.raises(SystemExit):
        collect_main([str(tmp_path / "sweep"), "--out", str(foreign)])
    assert foreign.read_bytes() == data
    out = tmp_path / "collected.nc"
    collect_main([str(tmp_path / "sweep"), "--out", str(out)])
    collect_main([str(tmp_path / "sweep"), "--out", str(out)])      # its own output: replaced
    assert xr.load_dataset(out).attrs["title"] == "vbi collected multirun"


def test_vbi_collect_refuses_a_directory_that_is_not_a_multirun(tmp_path, capsys):
    _result(tmp_path / "downloads" / "old", hydra=False)
    with pytest.raises(SystemExit) as exc:
        collect_main([str(tmp_path / "downloads")])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert "not a Hydra multirun directory: no multirun.yaml in it, and none of the 1 result.nc found below it " \
           "(old/result.nc) is in a job directory with a .hydra/ record" in err
    assert not (tmp_path / "downloads" / "collected.nc").exists()
    (tmp_path / "downloads" / "multirun.yaml").write_text("hydra: {}\n")     # Hydra's record of a sweep
    collect_main([str(tmp_path / "downloads")])
    assert xr.load_dataset(tmp_path / "downloads" / "collected.nc").sizes["run"] == 1
